"""pushpull: behaviour-based robot teams (missions, assemblages, a batched simulator)."""

# The name pushpull is installed under (pip install pushpull-robotics); the import package and
# the command are `pushpull`. Metadata look-ups use this one name.
DISTRIBUTION = "pushpull-robotics"

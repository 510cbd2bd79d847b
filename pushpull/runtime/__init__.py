"""The runtime: the compiled team, the step (sense, triggers, FSA states, assemblages, act) and
the percepts and neighbour searches behind it.

Everything here runs where the robots run, the Robotarium included, so it imports neither
pydantic nor the file formats (`pushpull.spec`): a team comes in compiled (`team`) or as plain
data (`program`). The behaviours and triggers it runs are the plugin contract at the package's
top level (`pushpull.behaviors`, `pushpull.triggers`, `pushpull.world`).
"""

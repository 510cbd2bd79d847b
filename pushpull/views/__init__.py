"""Pictures of missions and runs: trace figures, vector plots, animations, the replay page and
FSA diagrams, all in the one style of `views.style`."""

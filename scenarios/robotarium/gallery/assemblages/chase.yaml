# Chase, Robotarium scale (paper values in brackets; see docs/robotarium.md).
assemblage: Chase
description: Head for the centroid of the marks within 0.525 m.
behaviors:
  - behavior: Pursue
    params: {distance: 0.0, view: 0.525, role: mark, goal: goal}   # [0, 15] x 0.035
  - behavior: Repel
    label: Repel(marks)
    params: {sphere: 0.25, roles: [mark]}             # [1.5] floor: safety radius + 0.05
  - behavior: AvoidObstacle
    params: {sphere: 0.21, margin: 0.0175}            # [6, 0.5] x 0.035

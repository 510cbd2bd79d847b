# Back off, Robotarium scale (paper values in brackets; see docs/robotarium.md).
assemblage: BackOff
description: Wander off the obstacle.
behaviors:
  - behavior: AvoidObstacle
    params: {sphere: 0.28, margin: 0.0175}            # [8, 0.5] x 0.035
  - behavior: Repel
    label: Repel(marks)
    params: {sphere: 0.25, roles: [mark]}             # [4] floor: safety radius + 0.05
  - behavior: Wander
    gain: 1.0

# Guard, Robotarium scale (paper values in brackets; see docs/robotarium.md).
assemblage: Guard
description: Stay near the goal.
behaviors:
  - behavior: StayNear
    params: {anchors: [goal], radius: 0.14}           # [4] x 0.035
  - behavior: AvoidObstacle
    params: {sphere: 0.21, margin: 0.0175}            # [6, 0.5] x 0.035
  - behavior: Wander
    gain: 0.3

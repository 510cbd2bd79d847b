# Head for wp1, Robotarium scale (paper values in brackets; see docs/robotarium.md).
assemblage: GoTo_wp1
description: Head for wp1.
behaviors:
  - behavior: GoToGoal
    params: {goal: wp1}
  - behavior: AvoidObstacle
    params: {sphere: 0.105, margin: 0.0175}           # [3, 0.5] x 0.035
  - behavior: Wander
    gain: 0.3

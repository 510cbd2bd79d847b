# Head for wp2, Robotarium scale (paper values in brackets; see docs/robotarium.md).
assemblage: GoTo_wp2
description: Head for wp2.
behaviors:
  - behavior: GoToGoal
    params: {goal: wp2}
  - behavior: AvoidObstacle
    params: {sphere: 0.105, margin: 0.0175}           # [3, 0.5] x 0.035
  - behavior: Wander
    gain: 0.3

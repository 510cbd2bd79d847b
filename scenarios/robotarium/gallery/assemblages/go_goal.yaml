# Head for goal, Robotarium scale (paper values in brackets; see docs/robotarium.md).
assemblage: GoTo_goal
description: Head for goal.
behaviors:
  - behavior: GoToGoal
    params: {goal: goal}
  - behavior: AvoidObstacle
    params: {sphere: 0.105, margin: 0.0175}           # [3, 0.5] x 0.035
  - behavior: Wander
    gain: 0.3

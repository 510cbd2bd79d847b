# Head for the region goal, calling the marks on.
assemblage: GoTo_goal
description: Head for goal.
behaviors:
  - behavior: GoToGoal
    params: {goal: goal}
  - behavior: AvoidObstacle
    params: {sphere: 3.0, margin: 0.5}
  - behavior: Wander
    gain: 0.3

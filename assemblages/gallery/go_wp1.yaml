# Head for the region wp1, calling the marks on.
assemblage: GoTo_wp1
description: Head for wp1.
behaviors:
  - behavior: GoToGoal
    params: {goal: wp1}
  - behavior: AvoidObstacle
    params: {sphere: 3.0, margin: 0.5}
  - behavior: Wander
    gain: 0.3

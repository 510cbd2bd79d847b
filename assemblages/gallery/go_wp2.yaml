# Head for the region wp2, calling the marks on.
assemblage: GoTo_wp2
description: Head for wp2.
behaviors:
  - behavior: GoToGoal
    params: {goal: wp2}
  - behavior: AvoidObstacle
    params: {sphere: 3.0, margin: 0.5}
  - behavior: Wander
    gain: 0.3

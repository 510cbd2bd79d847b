# Go to goal (Appendix II): a shill once the pusher begins its pursuit.
assemblage: GoToGoal
description: Head for the goal with noise, avoiding obstacles.
behaviors:
  - behavior: GoToGoal
    gain: 1.0
    params: {goal: goal}
  - behavior: Wander
    gain: 0.7
    params: {persistence: 2}   # open in the paper; calibrated (docs/replication.md)
  - behavior: AvoidObstacle
    gain: 1.0
    params: {sphere: 3.2, margin: 0.5}   # 3 m [?] in the scan; calibrated

# Get loose: wander hard and keep clear of the obstacle (a pusher stuck against it).
assemblage: BackOff
description: Wander off the obstacle.
behaviors:
  - behavior: AvoidObstacle
    params: {sphere: 8.0, margin: 0.5}
  - behavior: Repel
    label: Repel(marks)
    params: {sphere: 4.0, roles: [mark]}
  - behavior: Wander
    gain: 1.0

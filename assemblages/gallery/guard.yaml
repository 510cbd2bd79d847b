# Stand guard at the goal: stay within a few metres of it, drifting a little.
assemblage: Guard
description: Stay near the goal.
behaviors:
  - behavior: StayNear
    params: {anchors: [goal], radius: 4.0}
  - behavior: AvoidObstacle
    params: {sphere: 6.0, margin: 0.5}
  - behavior: Wander
    gain: 0.3

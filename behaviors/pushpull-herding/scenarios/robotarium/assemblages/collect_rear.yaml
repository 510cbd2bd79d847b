# The rear shepherd's collection, Robotarium scale (paper-world values in brackets; see docs/robotarium.md).
assemblage: CollectRear
description: Head for the point behind the rearmost straggler, furthest from the centroid.
behaviors:
  - behavior: Collect
    gain: 1.0
    params: {role: mark, ignore_in: goal, spacing: 0.25, stragglers: behind}   # [2] as Drive's
  - behavior: Repel
    label: Spread(pushers)
    gain: 1.0
    params: {sphere: 0.25, roles: [pusher]}           # [5] floor: safety radius + 0.05
  - behavior: Repel
    label: Spread(marks)
    gain: 1.0
    params: {sphere: 0.25, roles: [mark]}             # [2.5] floor: safety radius + 0.05
  - behavior: AvoidObstacle
    gain: 1.0
    params: {sphere: 0.21, margin: 0.0175}            # [6, 0.5] x 0.035

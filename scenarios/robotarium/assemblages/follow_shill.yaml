# Follow shill, Robotarium scale (paper values in brackets; see docs/robotarium.md).
assemblage: FollowShill
description: Follow the closest seen shill, repelled by the pusher, other robots and obstacles.
behaviors:
  - behavior: FollowShill
    gain: 1.0
    params: {sphere: 0.7, role: shill}                # [10] 2 region radii
  - behavior: Repel
    label: Repel(pusher)
    gain: 1.0
    params: {sphere: 0.5, roles: [pusher]}            # [10]
  - behavior: AvoidObstacle
    gain: 1.0
    params: {sphere: 0.21, margin: 0.0175}            # [6, 0.5] x 0.035
  - behavior: Repel
    label: Repel(robots)
    gain: 1.0
    params: {sphere: 0.25, roles: [mark, shill]}      # [3.5] floor: safety radius + 0.08
  - behavior: Wander
    gain: 0.25
    params: {persistence: 3}

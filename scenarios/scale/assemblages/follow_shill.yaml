# Follow shill for a crowd: assemblages/follow_shill.yaml with a 40 m attraction sphere
# instead of the paper's 10 m. Twenty shills in a crowd of a thousand are far apart; with 10 m
# a mark finds none within reach and stays behind (8 of 1,000 marks reach the goal), with 40 m
# a group forms around the shills and follows them in (see docs/performance.md).
assemblage: FollowShill
description: Follow the closest seen shill, repelled by the pusher, other robots and obstacles.
behaviors:
  - behavior: FollowShill
    gain: 1.0
    params: {sphere: 40.0, role: shill}
  - behavior: Repel
    label: Repel(pusher)
    gain: 1.0
    params: {sphere: 10.0, roles: [pusher]}
  - behavior: AvoidObstacle
    gain: 1.0
    params: {sphere: 6.0, margin: 0.5}
  - behavior: Repel
    label: Repel(robots)
    gain: 1.0
    params: {sphere: 3.5, roles: [mark, shill]}
  - behavior: Wander
    gain: 0.25
    params: {persistence: 3}

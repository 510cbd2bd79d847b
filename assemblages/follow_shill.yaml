# Follow shill (Appendix II): a mark above its threshold.
assemblage: FollowShill
description: Follow the closest seen shill, repelled by the pusher, other robots and obstacles.
behaviors:
  - behavior: FollowShill
    gain: 1.0
    params: {sphere: 10.0, role: shill}
  - behavior: Repel
    label: Repel(pusher)
    gain: 1.35   # 1 [?] in the scan; calibrated (docs/replication.md)
    params: {sphere: 10.0, roles: [pusher]}
  - behavior: AvoidObstacle
    gain: 0.92   # 1 [?] in the scan; calibrated (docs/replication.md)
    params: {sphere: 6.0, margin: 0.5}
  - behavior: Repel
    label: Repel(robots)
    gain: 1.0
    params: {sphere: 3.5, roles: [mark, shill]}
  - behavior: Wander
    gain: 0.25
    params: {persistence: 1}   # open in the paper; calibrated (docs/replication.md)

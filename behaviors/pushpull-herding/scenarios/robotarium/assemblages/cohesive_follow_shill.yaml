# Cohesive follow shill, Robotarium scale: pushpull's scaled FollowShill
# (scenarios/robotarium/assemblages/follow_shill.yaml) plus Cohesion (paper-world values in
# brackets; see docs/robotarium.md).
assemblage: CohesiveFollowShill
description: Follow the closest seen shill and stay with the other robots one sees.
behaviors:
  - behavior: FollowShill
    gain: 1.0
    params: {sphere: 0.7, role: shill}                # [10] 2 region radii
  - behavior: Cohesion
    label: Cohesion(robots)
    # [0.5] a pull of 0.2 balances the 0.25 m repulsion of two marks at 0.2 m, the barrier's
    # radius, so that the behaviours, not the barrier, keep them apart
    gain: 0.2
    params: {sphere: 0.7, roles: [mark, shill]}       # [20] x 0.035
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
    params: {sphere: 0.25, roles: [mark, shill]}      # [3.5] floor: safety radius + 0.05
  - behavior: Wander
    gain: 0.25
    params: {persistence: 3}

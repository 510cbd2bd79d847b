# The paper's FollowShill assemblage plus Cohesion: marks that follow the shill while drawing
# together (the selfish herd the paper names as future work).
assemblage: CohesiveFollowShill
description: Follow the closest seen shill and stay with the other robots one sees.
behaviors:
  - behavior: FollowShill
    gain: 1.0
    params: {sphere: 10.0, role: shill}
  - behavior: Cohesion
    label: Cohesion(robots)
    gain: 0.5
    params: {sphere: 20.0, roles: [mark, shill]}   # marks cannot tell shills from marks
  - behavior: Repel
    label: Repel(pusher)
    gain: 1.35
    params: {sphere: 10.0, roles: [pusher]}
  - behavior: AvoidObstacle
    gain: 0.92
    params: {sphere: 6.0, margin: 0.5}
  - behavior: Repel
    label: Repel(robots)
    gain: 1.0
    params: {sphere: 3.5, roles: [mark, shill]}
  - behavior: Wander
    gain: 0.25
    params: {persistence: 1}

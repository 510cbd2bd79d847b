# The paper's world with the large obstacle, and a pusher that backs off when it is stuck against
# it (missions/gallery/pusher_recover.yaml).
name: gallery-stuck
description: Push and pull four marks past the large obstacle with a pusher that gets loose.
arena: {width: 240.0, height: 60.0}
regions:
  start: {center: [20.0, 40.0], radius: 10.0}
  goal: {center: [220.0, 40.0], radius: 10.0}
obstacles: [{center: [140.0, 40.0], radius: 10.0}]
team:
  mark:
    mission: ../../missions/mark.yaml
    count: 4
    placement: {uniform_in: start}
    attributes:
      threshold: {blocks: [1, 2]}
  shill:
    mission: ../../missions/shill.yaml
    count: 1
    placement: {uniform_in: start}
  pusher:
    mission: ../../missions/gallery/pusher_recover.yaml
    count: 1
    placement: {at: [[10.0, 40.0]]}
motion: {speed: 0.23, max_speed: 0.276, mode: clip, edges: clamp}
steps: 2000
seed: 1
stop_when: {all_in_region: {role: mark, region: goal}}
measure: {role: mark, region: goal}

# Twelve cohesive marks, a shill and a shepherd pusher in the paper's world (no obstacle):
# scenarios/default.yaml of pushpull with its team replaced.
name: herding-12
description: The paper's 12-mark condition with the herding marks and the shepherd pusher.
arena: {width: 240.0, height: 60.0}
regions:
  start: {center: [20.0, 40.0], radius: 10.0}
  goal: {center: [220.0, 40.0], radius: 10.0}
obstacles: []
team:
  mark:
    mission: ../missions/mark.yaml
    count: 12
    placement: {uniform_in: start}
    attributes:
      threshold: {blocks: [1, 2]}
  shill:
    mission: ../../../missions/shill.yaml
    count: 1
    placement: {uniform_in: start}
  pusher:
    mission: ../missions/pusher.yaml
    count: 1
    placement: {at: [[10.0, 40.0]]}  # behind the group: the start area's edge, away from the goal
motion: {speed: 0.221, max_speed: 0.265, mode: clip, edges: clamp}
steps: 2000
seed: 1
stop_when: {all_in_region: {role: mark, region: goal}}
measure: {role: mark, region: goal}

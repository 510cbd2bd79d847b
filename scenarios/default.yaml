# The paper's world (Section IV) with 4 marks, 1 shill, 1 pusher and no obstacle.
name: paper-default
description: Push and pull four marks from the start to the goal.
arena: {width: 240.0, height: 60.0}
regions:
  start: {center: [20.0, 40.0], radius: 10.0}
  goal: {center: [220.0, 40.0], radius: 10.0}
obstacles: []
team:
  mark:
    mission: ../missions/mark.yaml
    count: 4
    placement: {uniform_in: start}
    attributes:
      threshold: {blocks: [1, 2]}    # half the marks threshold 1, half threshold 2
  shill:
    mission: ../missions/shill.yaml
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

# The paper's hardware demonstration on the Georgia Tech Robotarium (Section IV.B): 3 marks,
# 1 shill, 1 pusher, no obstacle, in the Robotarium's arena x in [-1.6, 1.6] m, y in [-1, 1] m.
# Every distance, sphere and speed is scaled from the paper's world; docs/robotarium.md lists
# each value with its paper counterpart. For 0 or 2 shills use robotarium/no-shill.yaml or
# robotarium/two-shills.yaml (or edit the shill's count and give one 'at' point per shill).
name: robotarium
description: Push and pull three marks across the Robotarium arena with one shill.
arena: {width: 3.2, height: 2.0, origin: [-1.6, -1.0]}
regions:
  start: {center: [-0.9, 0.0], radius: 0.35}   # paper: (20, 40), radius 10; radius x 0.035
  goal: {center: [0.9, 0.0], radius: 0.35}     # 1.8 m apart (paper: 200 m)
obstacles: []
team:
  mark:
    mission: ../missions/mark.yaml
    count: 3
    placement:
      at: [[-0.7, 0.0], [-1.02, 0.32], [-1.02, -0.32]]
      jitter: 0.01
    attributes:
      threshold: {blocks: [1, 2]}    # thresholds 1, 1, 2
  shill:
    mission: ../missions/shill.yaml
    count: 1
    placement: {at: [[-0.56, -0.42]], jitter: 0.01}
  pusher:
    mission: ../missions/pusher.yaml
    count: 1
    placement: {at: [[-1.34, 0.0]]}     # behind the start area, away from the goal (paper: its edge)
motion: {speed: 0.0046, max_speed: 0.00552, mode: clip, edges: clamp}   # [0.23, 0.276] x 0.02
steps: 3000
seed: 1
stop_when: {all_in_region: {role: mark, region: goal}}
measure: {role: mark, region: goal}
# The paper's missions fly the scaled assemblages, in place of the paper-scale ones.
assemblages: [robotarium/assemblages]

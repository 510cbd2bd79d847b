# The Robotarium demonstration (../robotarium.yaml) with two shills.
name: robotarium-two-shills
description: Push and pull three marks across the Robotarium arena with two shills.
arena: {width: 3.2, height: 2.0, origin: [-1.6, -1.0]}
regions:
  start: {center: [-0.9, 0.0], radius: 0.35}   # [20, 40], 10: x 0.035 in radius
  goal: {center: [0.9, 0.0], radius: 0.35}     # 1.8 m apart (paper: 200 m)
obstacles: []
team:
  mark:
    mission: ../../missions/mark.yaml
    count: 3
    placement:
      at: [[-0.7, 0.0], [-1.02, 0.32], [-1.02, -0.32]]
      jitter: 0.01
    attributes:
      threshold: {blocks: [1, 2]}    # thresholds 1, 1, 2
  shill:
    mission: ../../missions/shill.yaml
    count: 2
    placement: {at: [[-0.56, -0.42], [-0.56, 0.42]], jitter: 0.01}
  pusher:
    mission: ../../missions/pusher.yaml
    count: 1
    placement: {at: [[-1.34, 0.0]]}     # behind the start area, away from the goal (paper: its edge)
motion: {speed: 0.0046, max_speed: 0.00552, mode: clip, edges: clamp}   # [0.23, 0.276] x 0.02
steps: 3000
seed: 1
stop_when: {all_in_region: {role: mark, region: goal}}
measure: {role: mark, region: goal}
# The paper's missions fly the scaled assemblages, in place of the paper-scale ones.
assemblages: [assemblages]

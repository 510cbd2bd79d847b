# The herding team on the Robotarium: pushpull's demonstration (scenarios/robotarium.yaml of
# pushpull) with this plugin's cohesive marks (missions/mark.yaml) and shepherd
# (missions/pusher.yaml; missions/pusher_rear.yaml flies here too), the paper's shill. The
# plugin's assemblages are scaled in robotarium/assemblages/, the paper's ones in pushpull's
# scenarios/robotarium/assemblages/: lengths x 0.035, speeds x 0.02 (docs/robotarium.md).
name: robotarium-herding
description: Herd three cohesive marks across the Robotarium arena with a shepherd and a shill.
arena: {width: 3.2, height: 2.0, origin: [-1.6, -1.0]}
regions:
  start: {center: [-0.9, 0.0], radius: 0.35}
  goal: {center: [0.9, 0.0], radius: 0.35}
obstacles: []
team:
  mark:
    mission: ../missions/mark.yaml
    count: 3
    placement:
      at: [[-0.7, 0.0], [-1.02, 0.32], [-1.02, -0.32]]
      jitter: 0.01
    attributes:
      threshold: {blocks: [1, 2]}
  shill:
    mission: ../../../missions/shill.yaml
    count: 1
    placement: {at: [[-0.56, -0.42]], jitter: 0.01}
  pusher:
    mission: ../missions/pusher.yaml
    params: {spacing: 0.25}                     # [2] as its scaled assemblages'
    count: 1
    placement: {at: [[-1.34, 0.0]]}
motion: {speed: 0.0046, max_speed: 0.00552, mode: clip, edges: clamp}
steps: 3000
seed: 1
stop_when: {all_in_region: {role: mark, region: goal}}
measure: {role: mark, region: goal}
assemblages: [../../../scenarios/robotarium/assemblages, robotarium/assemblages]

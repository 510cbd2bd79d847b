# The gallery's relay on the Robotarium (../gallery/relay.yaml), the shill flying
# missions/nested/relay.yaml: the same relay written as sub-missions two deep (its Relay
# state runs legs.yaml, whose legs each run leg.yaml), its range set for this scale. Lengths
# x 0.035, speeds x 0.02, as in docs/robotarium.md.
name: robotarium-nested-relay
description: Push and pull three marks across the Robotarium arena by way of wp1 and wp2, leg by leg.
arena: {width: 3.2, height: 2.0, origin: [-1.6, -1.0]}
regions:
  start: {center: [-0.9, 0.0], radius: 0.35}   # [20, 40], 10
  goal: {center: [0.9, 0.0], radius: 0.35}     # [220, 40], 10
  wp1: {center: [-0.27, -0.6], radius: 0.175}  # [90, 20], 5: 35% of the way, 20 m below it
  wp2: {center: [0.36, 0.175], radius: 0.175}  # [160, 45], 5: 70% of the way, 5 m above it
obstacles: []
team:
  mark:
    mission: ../../../missions/mark.yaml
    count: 3
    placement:
      at: [[-0.7, 0.0], [-1.02, 0.32], [-1.02, -0.32]]
      jitter: 0.01
    attributes:
      threshold: {blocks: [1, 2]}
  shill:
    mission: ../../../missions/nested/relay.yaml
    params: {within: 0.35}                      # [10] x 0.035
    count: 1
    placement: {at: [[-0.56, -0.42]], jitter: 0.01}
  pusher:
    mission: ../../../missions/pusher.yaml
    count: 1
    placement: {at: [[-1.34, 0.0]]}
motion: {speed: 0.0046, max_speed: 0.00552, mode: clip, edges: clamp}
steps: 3000
seed: 1
stop_when: {all_in_region: {role: mark, region: goal}}
measure: {role: mark, region: goal}
assemblages: [../assemblages, ../gallery/assemblages]

# The gallery's patrol (../../gallery/patrol.yaml) on the Robotarium: the demonstration's team
# (../../robotarium.yaml) and a sentry on patrol between wp1 and wp2 below the marks' way,
# flying missions/gallery/patrol_sentry.yaml as it is (its Patrol state runs the sub-mission
# patrol.yaml), its ranges set for this scale. Lengths x 0.035 across the way, the waypoints
# where the paper's lie along it; speeds x 0.02, as in docs/robotarium.md. The shill starts
# above the marks, clear of wp1. No stop_when: a run goes on for its 3000 steps.
name: robotarium-gallery-patrol
description: Push and pull three marks across the Robotarium arena past a sentry on patrol.
arena: {width: 3.2, height: 2.0, origin: [-1.6, -1.0]}
regions:
  start: {center: [-0.9, 0.0], radius: 0.35}   # [20, 40], 10
  goal: {center: [0.9, 0.0], radius: 0.35}     # [220, 40], 10
  wp1: {center: [-0.36, -0.56], radius: 0.175} # [80, 24], 5: 30% of the way, 16 m below it
  wp2: {center: [0.36, -0.56], radius: 0.175}  # [160, 24], 5: 70% of the way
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
    mission: ../../../missions/shill.yaml
    count: 1
    placement: {at: [[-0.56, 0.42]], jitter: 0.01}
  pusher:
    mission: ../../../missions/pusher.yaml
    count: 1
    placement: {at: [[-1.34, 0.0]]}
  sentry:
    mission: ../../../missions/gallery/patrol_sentry.yaml
    params: {range: 0.525, clear: 0.875}        # [15, 25] x 0.035
    count: 1
    placement: {at: [[-0.36, -0.56]]}           # at wp1, as in the paper's world
motion: {speed: 0.0046, max_speed: 0.00552, mode: clip, edges: clamp}
steps: 3000
seed: 1
measure: {role: mark, region: goal}
assemblages: [../assemblages, assemblages]

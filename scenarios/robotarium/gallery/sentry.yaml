# The gallery's sentry (../../gallery/sentry.yaml) on the Robotarium: the demonstration's team
# (../../robotarium.yaml) and a sentry at the goal flying missions/gallery/sentry.yaml as it is,
# its ranges set for this scale. Lengths x 0.035, speeds x 0.02, as in docs/robotarium.md.
# No stop_when: a run goes on for its 3000 steps after the marks are in.
name: robotarium-gallery-sentry
description: Push and pull three marks across the Robotarium arena to a goal guarded by a sentry.
arena: {width: 3.2, height: 2.0, origin: [-1.6, -1.0]}
regions:
  start: {center: [-0.9, 0.0], radius: 0.35}   # [20, 40], 10
  goal: {center: [0.9, 0.0], radius: 0.35}     # [220, 40], 10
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
    placement: {at: [[-0.56, -0.42]], jitter: 0.01}
  pusher:
    mission: ../../../missions/pusher.yaml
    count: 1
    placement: {at: [[-1.34, 0.0]]}
  sentry:
    mission: ../../../missions/gallery/sentry.yaml
    params: {range: 0.525, clear: 0.875}        # [15, 25] x 0.035
    count: 1
    placement: {at: [[1.075, 0.0]]}             # [225, 40]: 5 m past the goal's centre
motion: {speed: 0.0046, max_speed: 0.00552, mode: clip, edges: clamp}
steps: 3000
seed: 1
measure: {role: mark, region: goal}
assemblages: [../assemblages, assemblages]

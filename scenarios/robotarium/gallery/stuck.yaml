# The gallery's stuck pusher (../../gallery/stuck.yaml) on the Robotarium: the demonstration's
# team (../../robotarium.yaml) with a large obstacle on the way, the pusher flying
# missions/gallery/pusher_recover.yaml as it is, its distances set for this scale. Lengths
# x 0.035 (the obstacle 0.3 m, a little smaller, and nearer the middle, so that the marks can
# pass it and still reach the goal), speeds x 0.02, as in docs/robotarium.md.
name: robotarium-gallery-stuck
description: Push and pull three marks past an obstacle with a pusher that gets loose.
arena: {width: 3.2, height: 2.0, origin: [-1.6, -1.0]}
regions:
  start: {center: [-0.9, 0.0], radius: 0.35}   # [20, 40], 10
  goal: {center: [0.9, 0.0], radius: 0.35}     # [220, 40], 10
obstacles: [{center: [0.1, 0.0], radius: 0.3}] # [140, 40], 10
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
    mission: ../../../missions/gallery/pusher_recover.yaml
    # stuck: 1 m in 100 steps is 3.6% of the way the paper's top speed covers in them; the
    # same share here (x 0.02, the speeds' scale). obstacle: [12] x 0.035.
    params: {stuck: 0.02, obstacle: 0.42}
    count: 1
    placement: {at: [[-1.34, 0.0]]}
motion: {speed: 0.0046, max_speed: 0.00552, mode: clip, edges: clamp}
steps: 3000
seed: 1
stop_when: {all_in_region: {role: mark, region: goal}}
measure: {role: mark, region: goal}
assemblages: [../assemblages, assemblages]

# The paper's default world with a sentry at the goal (missions/gallery/sentry.yaml). No
# stop_when: every trial runs its full 2000 steps, so the sentry keeps guarding after the marks
# are in.
name: gallery-sentry
description: Push and pull four marks to a goal guarded by a sentry.
arena: {width: 240.0, height: 60.0}
regions:
  start: {center: [20.0, 40.0], radius: 10.0}
  goal: {center: [220.0, 40.0], radius: 10.0}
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
    mission: ../../missions/pusher.yaml
    count: 1
    placement: {at: [[10.0, 40.0]]}
  sentry:
    mission: ../../missions/gallery/sentry.yaml
    count: 1
    placement: {at: [[225.0, 40.0]]}
motion: {speed: 0.23, max_speed: 0.276, mode: clip, edges: clamp}
steps: 2000
seed: 1
measure: {role: mark, region: goal}

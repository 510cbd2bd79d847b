# The paper's default world with a sentry on patrol between two waypoints below the marks' way
# (missions/gallery/patrol_sentry.yaml, whose Patrol state runs the sub-mission patrol.yaml).
# No stop_when: every trial runs its full 2000 steps.
name: gallery-patrol
description: Push and pull four marks past a sentry on patrol between wp1 and wp2.
arena: {width: 240.0, height: 60.0}
regions:
  start: {center: [20.0, 40.0], radius: 10.0}
  goal: {center: [220.0, 40.0], radius: 10.0}
  wp1: {center: [80.0, 24.0], radius: 5.0}
  wp2: {center: [160.0, 24.0], radius: 5.0}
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
    mission: ../../missions/gallery/patrol_sentry.yaml
    count: 1
    placement: {at: [[80.0, 24.0]]}
motion: {speed: 0.23, max_speed: 0.276, mode: clip, edges: clamp}
steps: 2000
seed: 1
measure: {role: mark, region: goal}

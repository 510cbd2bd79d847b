# The paper's default world with two waypoints on the way to the goal, and a shill that leads
# the marks through them (missions/gallery/relay.yaml).
name: gallery-relay
description: Push and pull four marks to the goal by way of wp1 and wp2.
arena: {width: 240.0, height: 60.0}
regions:
  start: {center: [20.0, 40.0], radius: 10.0}
  goal: {center: [220.0, 40.0], radius: 10.0}
  wp1: {center: [90.0, 20.0], radius: 5.0}
  wp2: {center: [160.0, 45.0], radius: 5.0}
team:
  mark:
    mission: ../../missions/mark.yaml
    count: 4
    placement: {uniform_in: start}
    attributes:
      threshold: {blocks: [1, 2]}
  shill:
    mission: ../../missions/gallery/relay.yaml
    count: 1
    placement: {uniform_in: start}
  pusher:
    mission: ../../missions/pusher.yaml
    count: 1
    placement: {at: [[10.0, 40.0]]}
motion: {speed: 0.23, max_speed: 0.276, mode: clip, edges: clamp}
steps: 2000
seed: 1
stop_when: {all_in_region: {role: mark, region: goal}}
measure: {role: mark, region: goal}

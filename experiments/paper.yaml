# The simulation study of "Push and Pull" (Section IV): 2 x 3 x 6 = 36 conditions, 20 trials
# each, at most 2000 steps per trial (a trial stops early once every mark is in the goal: the
# base scenario's stop_when). Everything not set here comes from the base scenario, its
# missions and assemblages. Half the marks have threshold 1 and half 2 whatever their number:
# the scenario gives `threshold: {blocks: [1, 2]}`.
experiment: paper
description: Marks {4, 12} x obstacle {none, small, large} x team {1P2S, 1P1S, 1S, 2S, 3S, 1P}.
scenario: ../scenarios/default.yaml
trials: 20
steps: 2000
seed: 2019
factors:
  - name: marks
    description: how many marks are to be moved
    levels:
      - {label: 4, set: {team.mark.count: 4}}
      - {label: 12, set: {team.mark.count: 12}}
  - name: obstacle
    description: one circular obstacle midway on the line from start to goal, or none
    levels:
      - {label: none, set: {obstacles: []}}
      - {label: small, set: {obstacles: [{center: [140.0, 40.0], radius: 3.0}]}}
      - {label: large, set: {obstacles: [{center: [140.0, 40.0], radius: 10.0}]}}
  - name: team
    description: the shepherds, P = pushing agent, S = shill (pulling agent)
    levels:
      - {label: 1P2S, set: {team.pusher.count: 1, team.shill.count: 2}}
      - {label: 1P1S, set: {team.pusher.count: 1, team.shill.count: 1}}
      - {label: 1S, set: {team.pusher.count: 0, team.shill.count: 1}}
      - {label: 2S, set: {team.pusher.count: 0, team.shill.count: 2}}
      - {label: 3S, set: {team.pusher.count: 0, team.shill.count: 3}}
      - {label: 1P, set: {team.pusher.count: 1, team.shill.count: 0}}
# What the paper leaves open, for `pushpull experiment calibrate` (docs/replication.md): each
# open parameter with the range the paper allows. A value the paper prints is not open; the
# values its scan leaves ambiguous ([?] in MODEL.md) are, around the likely reading. `start` is
# the value shipped, where the search begins.
calibration:
  train_seeds: [101, 3]
  test_seeds: [7, 11]
  trials: 8
  evaluations: 60
  parameters:
    - name: speed
      set: motion.speed
      start: 0.221
      range: [0.21, 0.25]
      why: not printed; Tables 3-4 (about 1050 steps for a 190 m run) pin it near 0.23 m
    - name: max_speed
      set: motion.max_speed
      start: 0.265
      range: [0.25, 0.3]
      why: >-
        MissionLab saturates the summed vector at a maximum speed the paper does not give;
        Tables 3-4 and the no-obstacle cells bound it (at 0.33 to 0.36 m, or a ratio to the
        speed of 1.4 and more, X2 is in the thousands: every cell off)
    - name: mark_hold
      set: assemblages.FollowShill.behaviors.Wander.params.hold
      start: geometric
      choices: [geometric, fixed]
      why: how the noise holds its direction is not printed; MissionLab's NOISE holds it for a fixed persistence + 1 steps
    - name: mark_persistence
      set: assemblages.FollowShill.behaviors.Wander.params.persistence
      start: 1
      range: [1, 12]
      integer: true
      why: the noise persistence is not printed (CfgEdit proposes 10)
    - name: shill_persistence
      set: assemblages.GoToGoal.behaviors.Wander.params.persistence
      start: 2
      range: [1, 12]
      integer: true
      why: the noise persistence of the shill heading for the goal is not printed either
    - name: mark_obstacle_gain
      set: assemblages.FollowShill.behaviors.AvoidObstacle.gain
      start: 0.92
      range: [0.5, 1.5]
      why: Appendix II's gain of the marks' obstacle avoidance in FollowShill is ambiguous in the scan (1 [?])
    - name: mark_pusher_gain
      set: assemblages.FollowShill.behaviors.Repel(pusher).gain
      start: 1.35
      range: [0.5, 1.5]
      why: Appendix II's gain of the marks' repulsion from the pusher is ambiguous in the scan (1 [?])
    - name: shill_sphere
      set: assemblages.GoToGoal.behaviors.AvoidObstacle.params.sphere
      start: 3.2
      range: [1.5, 6.0]
      why: the shill's obstacle sphere in GoToGoal is ambiguous in the scan (3 m [?])
    - name: updates
      set: motion.updates
      start: synchronous
      choices: [synchronous, asynchronous]
      why: not said; MissionLab runs each robot as its own process (asynchronous)
    - name: mark_avoidance
      set: assemblages.FollowShill.behaviors.AvoidObstacle.behavior
      start: AvoidObstacle
      choices: [AvoidObstacle, SwirlObstacle]
      why: Appendix I prints the radial schema, MissionLab also has SWIRL_STATIC_OBSTACLES; last, as it renames the behaviour the gain above names
    - name: pusher_avoidance
      set: assemblages.PushToGoal.behaviors.AvoidObstacle.behavior
      start: AvoidObstacle
      choices: [AvoidObstacle, SwirlObstacle]
      why: as mark_avoidance, for the pusher
    - name: shill_avoidance
      set: assemblages.GoToGoal.behaviors.AvoidObstacle.behavior
      start: AvoidObstacle
      choices: [AvoidObstacle, SwirlObstacle]
      why: as mark_avoidance, for the shill (after shill_sphere, which names the behaviour)

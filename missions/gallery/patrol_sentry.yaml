# A sentry that patrols between two waypoints (the sub-mission patrol.yaml), runs at
# any mark within 15 m, and goes back on patrol once no mark is within 25 m. When the patrol
# ends (enough marks in the goal) it guards the goal.
role: sentry
description: Patrol, pursue marks that come close, and guard the goal at the end.
assemblages: [../../assemblages, ../../assemblages/gallery]
initial: Patrol
states:
  Patrol:
    mission: patrol.yaml
    params: {a: wp1, b: wp2, enough: 3}
    exits: {Relieved: Guard}
  Pursue:
    assemblage: Chase
  Guard:
    assemblage: Guard
    final: true
transitions:
  - from: Patrol
    to: Pursue
    when: {near: {role: mark, range: 15.0, count: 1}}
  - from: Pursue
    to: Patrol
    when: {far: {role: mark, range: 25.0}}

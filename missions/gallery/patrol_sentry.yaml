# A sentry that patrols between two waypoints (the sub-mission patrol.yaml), runs at
# any mark within 15 m, and goes back on patrol once no mark is within 25 m. When the patrol
# ends (enough marks in the goal) it guards the goal.
role: sentry
description: Patrol, pursue marks that come close, and guard the goal at the end.
assemblages: [../../assemblages, ../../assemblages/gallery]
params:
  range: 15.0     # how close a mark must come to interrupt the patrol (m)
  clear: 25.0     # how far every mark must be for it to go back on patrol (m)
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
    when: {near: {role: mark, range: "${range}", count: 1}}
  - from: Pursue
    to: Patrol
    when: {far: {role: mark, range: "${clear}"}}

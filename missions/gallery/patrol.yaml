# A patrol between two regions, used as a sub-mission: it needs no role (it takes its
# parent's), and its regions are parameters. It ends (the exit state Relieved) once enough
# marks are in the goal.
description: Walk between two regions until enough marks are in the goal.
assemblages: [../../assemblages, ../../assemblages/gallery]
params:
  a: wp1
  b: wp2
  enough: 3
initial: Go_a
states:
  Go_a:
    assemblage: GoTo_${a}
  Go_b:
    assemblage: GoTo_${b}
  Relieved:
    assemblage: Hold
    final: true
transitions:
  - {from: Go_a, to: Go_b, when: {in_region: {region: "${a}"}}}
  - {from: Go_b, to: Go_a, when: {in_region: {region: "${b}"}}}
  - from: Go_b
    to: Relieved
    when: {count_in_region: {role: mark, region: goal, at_least: "${enough}"}}

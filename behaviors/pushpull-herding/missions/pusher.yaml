# A shepherd pusher (after Strombom et al. 2014): drive the group, but collect it first when
# it has split. The driving state keeps the paper's name, PushToGoal, which the shills watch.
role: pusher
description: Wait behind the group, then drive it to the goal, collecting stragglers whenever it splits.
assemblages: [../assemblages/drive.yaml, ../assemblages/collect.yaml, ../../../assemblages/hold.yaml]
params:
  spacing: 2.0    # group_split's r_a: split beyond spacing * N^(2/3) from the centroid (m)
initial: Pause
states:
  Pause:
    assemblage: Hold
  PushToGoal:
    assemblage: Drive
    urges: true
  Collect:
    assemblage: Collect
    urges: true
  Done:
    assemblage: Hold
    final: true
transitions:
  - from: Pause
    to: PushToGoal
    when: {after: {steps: 50}}
  - from: PushToGoal
    to: Done
    when: {all_in_region: {role: mark, region: goal}}
  - from: Collect
    to: Done
    when: {all_in_region: {role: mark, region: goal}}
  - from: PushToGoal
    to: Collect
    when: {group_split: {role: mark, ignore_in: goal, spacing: "${spacing}"}}
  - from: Collect
    to: PushToGoal
    when: {not: {group_split: {role: mark, ignore_in: goal, spacing: "${spacing}"}}}

# The shepherd of pusher.yaml, collecting only stragglers behind the group's centroid (seen
# from the goal): the marks ahead of it are the ones the shills pull along.
role: pusher
description: Wait behind the group, then drive it to the goal, collecting the stragglers left behind.
assemblages: [../assemblages/drive.yaml, ../assemblages/collect_rear.yaml, ../../../assemblages/hold.yaml]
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
    assemblage: CollectRear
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
    when: {group_split: {role: mark, ignore_in: goal, spacing: "${spacing}", stragglers: behind}}
  - from: Collect
    to: PushToGoal
    when: {not: {group_split: {role: mark, ignore_in: goal, spacing: "${spacing}", stragglers: behind}}}

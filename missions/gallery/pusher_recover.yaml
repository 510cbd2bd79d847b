# The paper's pusher, able to get loose: when it has moved less than 1 m in 100 steps while
# within 12 m of the obstacle (behind marks held up by it), it backs off for a while, then
# pushes again.
role: pusher
description: Push the marks to the goal; back off when stuck against the obstacle.
assemblages: [../../assemblages, ../../assemblages/gallery]
params:
  stuck: 1.0      # moving less than this in 100 steps is being stuck (m)
  obstacle: 12.0  # ... while this close to the obstacle's surface (m)
initial: Pause
states:
  Pause:
    assemblage: Hold
  PushToGoal:
    assemblage: PushToGoal
    urges: true
  BackOff:
    assemblage: BackOff
  Done:
    assemblage: Hold
    final: true
transitions:
  - {from: Pause, to: PushToGoal, when: {after: {steps: 50}}}
  - from: PushToGoal
    to: Done
    when: {all_in_region: {role: mark, region: goal}}
  - from: PushToGoal
    to: BackOff
    when:
      all_of:
        - moved_less: {distance: "${stuck}", steps: 100}
        - near_obstacle: {range: "${obstacle}"}
  - from: BackOff
    to: PushToGoal
    when: {any_of: [{after: {steps: 80}}, {chance: {p: 0.02}}]}

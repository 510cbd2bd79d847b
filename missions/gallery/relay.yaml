# A shill that leads the marks through two waypoints: at each it waits until at least two marks
# are within 10 m (or 300 steps have passed), then calls them on to the next.
role: shill
description: Lead the marks through wp1 and wp2 to the goal, waiting for them at each.
assemblages: [../../assemblages, ../../assemblages/gallery]
params:
  gather: 2       # marks that must have caught up before going on
  within: 10.0    # how close to the shill they must be (m)
initial: Blend
states:
  Blend:
    assemblage: AnchoredWander
  ToWp1:
    assemblage: GoTo_wp1
    urges: true
  AtWp1:
    assemblage: Hold
    urges: true
  ToWp2:
    assemblage: GoTo_wp2
    urges: true
  AtWp2:
    assemblage: Hold
    urges: true
  ToGoal:
    assemblage: GoTo_goal
    urges: true
    final: true
transitions:
  - {from: Blend, to: ToWp1, when: {role_state: {role: pusher, states: [PushToGoal]}}}
  - {from: ToWp1, to: AtWp1, when: {in_region: {region: wp1}}}
  - from: AtWp1
    to: ToWp2
    when: {any_of: [{near: {role: mark, range: "${within}", count: "${gather}"}}, {after: {steps: 300}}]}
  - {from: ToWp2, to: AtWp2, when: {in_region: {region: wp2}}}
  - from: AtWp2
    to: ToGoal
    when: {any_of: [{near: {role: mark, range: "${within}", count: "${gather}"}}, {after: {steps: 300}}]}

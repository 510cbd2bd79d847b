# The relay's two legs, used as a sub-mission: leg.yaml to wp1, then leg.yaml to wp2 (one file,
# run twice with other values). A leg that takes too long is left for the next one: the
# transition from Leg1 is tried before the leg's own and counts the steps since Leg1 began.
description: Lead the marks through wp1, then wp2.
assemblages: [../../assemblages]
params:
  gather: 2
  within: 10.0
  give_up: 1200   # steps after which the first leg is left for the second
initial: Leg1
states:
  Leg1:
    mission: leg.yaml
    params: {to: wp1, gather: "${gather}", within: "${within}"}
    exits: {Arrived: Leg2}
  Leg2:
    mission: leg.yaml
    params: {to: wp2, gather: "${gather}", within: "${within}"}
    exits: {Arrived: Through}
  Through:
    assemblage: Hold
    final: true
transitions:
  - {from: Leg1, to: Leg2, when: {after: {steps: "${give_up}"}}}

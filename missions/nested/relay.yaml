# The gallery's relay shill (missions/gallery/relay.yaml) written with sub-missions, two deep:
# its Relay state runs legs.yaml, whose two states each run leg.yaml. Its flat states are
# Blend, Relay/Leg1/Go, Relay/Leg1/Wait, Relay/Leg2/Go, Relay/Leg2/Wait and ToGoal. It flies in
# any scenario with regions wp1 and wp2 (scenarios/gallery/relay.yaml,
# scenarios/robotarium/nested/relay.yaml).
role: shill
description: Lead the marks through wp1 and wp2 to the goal, waiting for them at each.
assemblages: [../../assemblages, ../../assemblages/gallery]
params:
  gather: 2       # marks that must have caught up before going on
  within: 10.0    # how close to the shill they must be (m)
  give_up: 2400   # steps after which the shill heads for the goal, wherever it is
initial: Blend
states:
  Blend:
    assemblage: AnchoredWander
  Relay:
    mission: legs.yaml
    params: {gather: "${gather}", within: "${within}"}
    exits: {Through: ToGoal}
  ToGoal:
    assemblage: GoTo_goal
    urges: true
    final: true
transitions:
  - {from: Blend, to: Relay, when: {role_state: {role: pusher, states: [PushToGoal]}}}
  - {from: Relay, to: ToGoal, when: {after: {steps: "${give_up}"}}}

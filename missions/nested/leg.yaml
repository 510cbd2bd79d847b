# One leg of a relay, used as a sub-mission (it takes its parent's role): head for a region,
# calling the marks on, and wait there until enough of them have caught up, or long enough. It
# ends in the exit state Arrived.
description: Lead the marks to one region and wait for them there.
assemblages: [../../assemblages, ../../assemblages/gallery]
params:
  to: wp1         # the region
  gather: 2       # marks that must have caught up
  within: 10.0    # how close to the shill they must be (m)
  wait: 300       # steps to wait for them at most
initial: Go
states:
  Go:
    assemblage: GoTo_${to}
    urges: true
  Wait:
    assemblage: Hold
    urges: true
  Arrived:
    assemblage: Hold
    final: true
transitions:
  - {from: Go, to: Wait, when: {in_region: {region: "${to}"}}}
  - from: Wait
    to: Arrived
    when: {any_of: [{near: {role: mark, range: "${within}", count: "${gather}"}}, {after: {steps: "${wait}"}}]}

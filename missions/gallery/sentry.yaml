# A sentry at the goal: it runs at any mark that comes within 15 m of it, and goes back to its
# post once no mark is within 25 m.
role: sentry
description: Guard the goal; pursue a mark that comes within range.
assemblages: [../../assemblages, ../../assemblages/gallery]
params:
  range: 15.0     # how close a mark must come to set the sentry off (m)
  clear: 25.0     # how far every mark must be for it to go back to its post (m)
initial: Guard
states:
  Guard:
    assemblage: Guard
  Pursue:
    assemblage: Chase
transitions:
  - from: Guard
    to: Pursue
    when: {near: {role: mark, range: "${range}", count: 1}}
  - from: Pursue
    to: Guard
    when: {far: {role: mark, range: "${clear}"}}

# The shepherd's drive, Robotarium scale (paper-world values in brackets; see docs/robotarium.md).
assemblage: Drive
description: Head for the point behind the group's centroid, on the far side from the goal.
behaviors:
  - behavior: Drive
    gain: 1.0
    # spacing [2]: the marks' repulsion while wandering, as in the paper's world (0.25 m
    # here), which puts the driving point 0.43 m behind 3 marks, inside their 0.5 m Repel(pusher)
    params: {role: mark, goal: goal, ignore_in: goal, spacing: 0.25}
  - behavior: Repel
    label: Spread(pushers)
    gain: 1.0
    params: {sphere: 0.25, roles: [pusher]}           # [5] floor: safety radius + 0.05
  - behavior: Repel
    label: Spread(marks)
    gain: 1.0
    params: {sphere: 0.25, roles: [mark]}             # [2.5] floor: safety radius + 0.05
  - behavior: AvoidObstacle
    gain: 1.0
    params: {sphere: 0.21, margin: 0.0175}            # [6, 0.5] x 0.035

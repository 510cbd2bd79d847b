# Run at the marks in view: Pursue with no pursuit distance heads for their centroid.
assemblage: Chase
description: Head for the centroid of the marks within 15 m.
behaviors:
  - behavior: Pursue
    params: {distance: 0.0, view: 15.0, role: mark, goal: goal}
  - behavior: Repel
    label: Repel(marks)
    params: {sphere: 1.5, roles: [mark]}
  - behavior: AvoidObstacle
    params: {sphere: 6.0, margin: 0.5}

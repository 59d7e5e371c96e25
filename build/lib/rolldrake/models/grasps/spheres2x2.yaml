# Two touching spheres, each held by two fingers (soft-finger rolling contacts).
dimension: 3
friction: 0.5
objects:
  - {name: a, radius: 0.05, mass: 0.5, position: [-0.05, 0.0, 0.0]}
  - {name: b, radius: 0.05, mass: 0.5, position: [ 0.05, 0.0, 0.0]}
finger_contacts:
  - {finger: f1, object: a, direction: [-1.0, 0.6, 0.4]}
  - {finger: f2, object: a, direction: [-1.0, -0.6, -0.4]}
  - {finger: f3, object: b, direction: [1.0, 0.6, -0.4]}
  - {finger: f4, object: b, direction: [1.0, -0.6, 0.4]}
object_contacts:
  - [a, b]

# Two touching discs of 8 and 6 cm radius, two fingers on each (Fig. 3(c)'s
# pattern): the ordinary grasp the fixed-shape generated hand refused with 2
# and 3 joints (docs/decisions/hand-design.md).
dimension: 2
friction: 0.5
objects:
  - {name: big,   radius: 0.08, mass: 0.5, position: [-0.08, 0.0]}
  - {name: small, radius: 0.06, mass: 0.3, position: [ 0.06, 0.0]}
finger_contacts:
  - {finger: f1, object: big,   angle_deg: 225}
  - {finger: f2, object: big,   angle_deg: 135}
  - {finger: f3, object: small, angle_deg: 45}
  - {finger: f4, object: small, angle_deg: -45}
object_contacts:
  - [big, small]

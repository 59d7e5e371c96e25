# Fig. 3(d): four discs packed as two triangles sharing an edge (five contacts
# between objects), one finger on each disc from outside.
dimension: 2
friction: 0.5
objects:
  - {name: bottom, radius: 0.1, mass: 1.0, position: [0.0, 0.0]}
  - {name: left,   radius: 0.1, mass: 1.0, position: [-0.1, 0.17320508]}
  - {name: right,  radius: 0.1, mass: 1.0, position: [ 0.1, 0.17320508]}
  - {name: top,    radius: 0.1, mass: 1.0, position: [0.0, 0.34641016]}
finger_contacts:
  - {finger: f1, object: bottom, angle_deg: 250}
  - {finger: f2, object: left,   angle_deg: 170}
  - {finger: f3, object: right,  angle_deg: 10}
  - {finger: f4, object: top,    angle_deg: 80}
object_contacts:
  - [bottom, left]
  - [bottom, right]
  - [left, right]
  - [left, top]
  - [right, top]

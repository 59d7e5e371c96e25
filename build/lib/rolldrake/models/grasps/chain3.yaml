# Three discs in a row, two fingers on each: the end discs as in Fig. 3(c)
# (225/135 and 45/-45 deg), the middle one from above and below.
dimension: 2
friction: 0.5
objects:
  - {name: d0, radius: 0.1, mass: 1.0, position: [-0.2, 0.0]}
  - {name: d1, radius: 0.1, mass: 1.0, position: [0.0, 0.0]}
  - {name: d2, radius: 0.1, mass: 1.0, position: [0.2, 0.0]}
finger_contacts:
  - {finger: f1, object: d0, angle_deg: 225}
  - {finger: f2, object: d0, angle_deg: 135}
  - {finger: f3, object: d1, angle_deg: 90}
  - {finger: f4, object: d1, angle_deg: -90}
  - {finger: f5, object: d2, angle_deg: 45}
  - {finger: f6, object: d2, angle_deg: -45}
object_contacts:
  - [d0, d1]
  - [d1, d2]

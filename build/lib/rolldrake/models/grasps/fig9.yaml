# Fig. 9: three discs touching in a loop (1-2, 2-3, 1-3), finger 1 on disc 1
# and finger 2 on disc 3 (Appendix I).
dimension: 2
friction: 0.5
objects:
  - {name: o1, radius: 0.1, mass: 1.0, position: [-0.1, 0.0]}
  - {name: o2, radius: 0.1, mass: 1.0, position: [0.0, 0.17320508]}
  - {name: o3, radius: 0.1, mass: 1.0, position: [0.1, 0.0]}
finger_contacts:
  - {finger: f1, object: o1, angle_deg: 200}
  - {finger: f2, object: o3, angle_deg: -20}
object_contacts:
  - [o1, o2]
  - [o2, o3]
  - [o1, o3]

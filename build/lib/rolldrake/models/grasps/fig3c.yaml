# Fig. 3(c): two discs, two fingers on each (above and below); the grasp of
# the Section VIII-B tracking simulation, zeta = (x_B1, y_B1, phi_B1, y_B2), eq. 27.
dimension: 2
friction: 0.5
objects:
  - {name: left,  radius: 0.1, mass: 1.0, position: [-0.1, 0.0]}
  - {name: right, radius: 0.1, mass: 1.0, position: [ 0.1, 0.0]}
finger_contacts:
  - {finger: f1, object: left,  angle_deg: 225}
  - {finger: f2, object: left,  angle_deg: 135}
  - {finger: f3, object: right, angle_deg: 45}
  - {finger: f4, object: right, angle_deg: -45}
object_contacts:
  - [left, right]
zeta: [left.x, left.y, left.phi, right.y]

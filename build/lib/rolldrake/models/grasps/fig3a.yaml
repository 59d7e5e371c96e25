# Fig. 3(a): two discs side by side, one finger on each, below the line of
# centres (Section X: "contact points ... lower than the horizontal line").
dimension: 2
friction: 0.5
objects:
  - {name: left,  radius: 0.1, mass: 1.0, position: [-0.1, 0.0]}
  - {name: right, radius: 0.1, mass: 1.0, position: [ 0.1, 0.0]}
finger_contacts:
  - {finger: f1, object: left,  angle_deg: 225}
  - {finger: f2, object: right, angle_deg: -45}
object_contacts:
  - [left, right]

# Section X (Fig. 8): two cylinders on a table, one finger link on each, the
# contacts 45 deg below the line of centres (a grasp of the Fig. 3(a) kind).
# Sizes, masses and friction are ours (the paper gives none; docs/decisions/lift-parameters.md).
dimension: 2
friction: 0.8
objects:
  - {name: left,  radius: 0.05, mass: 0.2, position: [-0.05, 0.0]}
  - {name: right, radius: 0.05, mass: 0.2, position: [ 0.05, 0.0]}
finger_contacts:
  - {finger: f1, object: left,  angle_deg: 225}
  - {finger: f2, object: right, angle_deg: -45}
object_contacts:
  - [left, right]

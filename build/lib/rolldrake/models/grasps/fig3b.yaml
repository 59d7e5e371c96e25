# Fig. 3(b): as (a), but the fingers touch on the line of centres, so with the
# fingers fixed both discs can still roll vertically (Ker L != 0).
dimension: 2
friction: 0.5
objects:
  - {name: left,  radius: 0.1, mass: 1.0, position: [-0.1, 0.0]}
  - {name: right, radius: 0.1, mass: 1.0, position: [ 0.1, 0.0]}
finger_contacts:
  - {finger: f1, object: left,  angle_deg: 180}
  - {finger: f2, object: right, angle_deg: 0}
object_contacts:
  - [left, right]

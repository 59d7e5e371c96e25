# One disc held by three fingers 120 deg apart (a single object: m = 1,
# I_M = 3, zeta = (x, y, phi) of the disc).
dimension: 2
friction: 0.5
objects:
  - {name: disc, radius: 0.1, mass: 1.0, position: [0.0, 0.0]}
finger_contacts:
  - {finger: f1, object: disc, angle_deg: 90}
  - {finger: f2, object: disc, angle_deg: 210}
  - {finger: f3, object: disc, angle_deg: 330}

# One sphere held by three fingers 120 degrees apart, slightly below the equator.
dimension: 3
friction: 0.5
objects:
  - {name: ball, radius: 0.05, mass: 0.5, position: [0.0, 0.0, 0.0]}
finger_contacts:
  - {finger: f1, object: ball, direction: [1.0, 0.0, -0.3]}
  - {finger: f2, object: ball, direction: [-0.5, 0.8660254, -0.3]}
  - {finger: f3, object: ball, direction: [-0.5, -0.8660254, -0.3]}

# The Section IX experiment (Fig. 7): two discs of radius 0.01 m held by the
# three planar three-joint fingers of the Hiroshima Hand, each disc touching
# the third link of its fingers. Which finger touches which disc and where is
# not in the paper (docs/decisions/hands-and-physical-numbers.md): f1 from below-left and f2 from
# above-left hold the left disc against the right one, f3 pushes the right
# disc from the right. The normals pass through the centres, so a squeeze
# along them holds the discs without friction (the friction margin that
# `rolldrake analyze` prints is 1; docs/decisions/friction-margin.md). 10 g discs.
dimension: 2
friction: 0.5
objects:
  - {name: left,  radius: 0.01, mass: 0.01, position: [-0.01, 0.0]}
  - {name: right, radius: 0.01, mass: 0.01, position: [ 0.01, 0.0]}
finger_contacts:            # angle on the disc from world +x
  - {finger: f1, object: left,  angle_deg: 270}
  - {finger: f2, object: left,  angle_deg: 135}
  - {finger: f3, object: right, angle_deg: 0}
object_contacts:
  - [left, right]
zeta: [left.x, left.y, left.phi, right.y]   # eq. 27

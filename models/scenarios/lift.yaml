# Section X, Fig. 8: two cylinders lifted from a table by constant finger
# torques (`rolldrake lift`). Every number is ours (the paper gives none);
# docs/decisions/lift-parameters.md says why.
grasp: package://rolldrake/grasps/lift.yaml
finger:
  link_lengths: [0.06, 0.08, 0.05]   # proximal, middle, distal [m]
  bends_deg: [45.0, 45.0]            # the design posture: each link turns 45 deg towards the disc
  contact_offset: 0.04               # the contact on the distal link, from its joint [m]
  link_width: 0.006
  link_mass: 0.02
  torques: [0.4, 0.4, 0.2]           # left finger, closing positive [N m]; the right one mirrored
  damping: 0.002
  q_span_deg: 120.0
table: {friction: 0.5, thickness: 0.02, half_width: 0.25}
duration: 2.0
log_period: 0.005

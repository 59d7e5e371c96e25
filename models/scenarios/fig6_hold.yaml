# The Fig. 6 run (fig6.yaml) followed by 60 s of holding still: y_B2 rises
# 0.01 m over the first second, then zeta_d stays constant until t = 61 s.
# Every contact must be kept with errors below 1 mm and 1 mrad, with point
# and (--contact hydroelastic) hydroelastic contact (docs/decisions/internal-force-command.md,
# the long holds). Point contact takes about a minute; hydroelastic about 15.
grasp: package://rolldrake/grasps/fig3c.yaml
hand: package://rolldrake/hand_fig3c.sdf
moves:
  - {zeta: right.y, delta: 0.01, start: 0.0, end: 1.0}
initial_error: {left.x: 0.004, left.y: -0.004, left.phi: 0.04, right.y: 0.004}   # m, m, rad, m
duration: 61.0
kp: 1000
kv: 20
internal_force:
  mode: qp
  min_normal: 4.0
  friction_margin: 0.6
  period: 0.02
  tangential_weight: 1.0e+4   # without it the finger contacts creep and f3 is lost at 55 s
contact:
  # hydroelastic only: the discs' tetrahedra of 0.1 r, not 0.2 r: the coarser mesh puts the
  # centre of pressure off the contact point, a steady 2.3 mrad error in phi_B1 while holding
  mesh_resolution: 0.1
gravity: [0, -9.81, 0]
plant:
  time_step: 0.001
  contact_model: point
  discrete_contact_approximation: sap
  use_sampled_output_ports: false
  sap_near_rigid_threshold: 0.1
control_period: 0.004
log_period: 0.008
slip_threshold: 0.01
divergence_error: 0.05
settle_time: 0.02

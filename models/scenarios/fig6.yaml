# The Section VIII-B / Fig. 6 tracking run: two discs held by the four-finger
# hand of Fig. 3(c); x_B1, y_B1, phi_B1 held, y_B2 rising 0.01 m over 1 s (the amount of the Section IX experiment),
# from an initial error. Gains and masses as in the paper.
grasp: package://rolldrake/grasps/fig3c.yaml
hand: package://rolldrake/hand_fig3c.sdf
object_model: package://rolldrake/disc.sdf
initial_error: [0.004, -0.004, 0.04, 0.004]   # x_B1 [m], y_B1 [m], phi_B1 [rad], y_B2 [m]
rise: 0.01
rise_time: 1.0
duration: 1.0
kp: [1000, 1000, 1000, 1000]
kv: [20, 20, 20, 20]
internal_force:
  mode: qp
  min_normal: 4.0
  friction_margin: 0.6
  period: 0.02
gravity: [0, -9.81, 0]
plant:
  time_step: 0.001
  contact_model: point
  discrete_contact_approximation: sap
  use_sampled_output_ports: false   # contact results computed when the monitor reads them, not at every step
control_period: 0.004   # eq. 25 sampled at 250 Hz and held (0: every plant step)
log_period: 0.008      # a multiple of control_period: loggers reuse its geometry
slip_threshold: 0.01
divergence_error: 0.05
settle_time: 0.02

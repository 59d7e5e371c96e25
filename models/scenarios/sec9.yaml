# The Section IX experiment (Fig. 7): two discs (radius 0.01 m, 10 g) held by
# the three three-joint fingers of models/hand_sec9.sdf in the vertical plane;
# x_B1, y_B1, phi_B1 held at their initial values while y_B2 rises 0.01 m in
# 1 s (minimum jerk), then 0.5 s of hold. The joints are velocity servos
# (Drake's PD-controlled actuators) driven by eq. 28,
#   theta_dot = K J_F^+ C (zeta_d - zeta),  C = D_LB B,  K = k I,
# with a self-motion term in the null space of J_F. Eq. 28 has no
# internal-force term: the grasp starts preloaded (internal_force below picks
# the squeeze once, at t = 0). Decisions: docs/decisions/experiment-eq28.md.
grasp: package://rolldrake/grasps/sec9.yaml
hand: package://rolldrake/hand_sec9.sdf
moves:
  - {zeta: right.y, delta: 0.01, start: 0.0, end: 1.0}
duration: 1.5
eq28:
  k: 20.0             # 1/s: the lag during the rise is about zeta_d_dot / k (0.94 mm at the peak)
  feed_forward: false # true: theta_dot = J_F^+ C (zeta_d_dot + K (zeta_d - zeta))
  self_motion: 5.0    # 1/s, towards the starting posture, in the null space of J_F
servo:
  kp: 1.0             # N m/rad
  kd: 0.02            # N m s/rad
internal_force:       # the starting preload (once): every contact >= min_normal, inside 0.6 mu
  mode: qp
  min_normal: 0.3
  friction_margin: 0.6
  period: 0.04      # unused by the experiment (the preload is chosen once); a multiple of control_period
gravity: [0, -9.81, 0]
plant:
  time_step: 0.001
  contact_model: point
  discrete_contact_approximation: sap
  use_sampled_output_ports: false
  sap_near_rigid_threshold: 0.1
control_period: 0.008   # eq. 28 sampled at 125 Hz (40 times its bandwidth K) and held; the servos act at every 1 ms plant step
log_period: 0.016       # loggers and run checks at 62.5 Hz
slip_threshold: 0.01
divergence_error: 0.05
settle_time: 0.02
tolerance: 0.0005        # final errors are judged against 0.5 mm
tolerance_angle: 0.005   # and 5 mrad

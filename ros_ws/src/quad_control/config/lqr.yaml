# Defaults of the controller node with the Chapter 2 LQR core (thesis section 2.3).
# Q1 = diag(q_pos I3, q_vel I3), R1 = r_pos I3; Q2 = diag(q_att I3, q_rate I3), R2 = r_att I3.
# The thesis does not print its weights; these give position poles at about -1.35 +- 1.15j and
# attitude poles at about -3.5 +- 2.7j (rad/s).
/**/controller_node:
  ros__parameters:
    controller: lqr
    control_rate_hz: 100.0
    reference_source: trajectory
    trajectory: chapter2
    # mass_kg, inertia_kgm2 (the nominal model): the default vehicle file's,
    # quad_core/vehicles/thesis_ch2.yaml (3.5 kg, diag(0.13, 0.13, 0.13) kg m^2)
    lqr:
      q_pos: 10.0
      q_vel: 1.0
      r_pos: 1.0
      q_att: 400.0
      q_rate: 10.0
      r_att: 1.0
    thrust_min_n: 0.5
    thrust_max_n: 150.0
    max_tilt_rad: 1.0
    odom_timeout_s: 0.5
    reference_timeout_s: 0.5

# Defaults of the simulator node (quad_sim/sim_node) and the clock (quad_sim/sim_clock).
# The vehicle: quad_core/vehicles/thesis_ch2.yaml, the Chapter 2 vehicle.
/**/sim_node:
  ros__parameters:
    quad_id: 1
    # mass_kg, inertia_kgm2, max_thrust_n, max_torque_nm: the vehicle file's unless given
    # (quad_core/vehicles/thesis_ch2.yaml: 3.5 kg, diag(0.13, 0.13, 0.13) kg m^2, 200 N, 20 N m)
    vehicle: thesis_ch2
    initial_position_m: [0.0, 0.0, 0.0]
    initial_velocity_mps: [0.0, 0.0, 0.0]
    initial_yaw_rad: 0.0
    initial_roll_pitch_rad: [0.0, 0.0]
    physics_rate_hz: 1000.0
    publish_rate_hz: 100.0
    d1_bound_mps2: 0.0
    d2_bound_nm: 0.0
    disturbance_seed: 0
    disturbance_profile: white     # white | constant | sinusoid | step (at d1/d2 bounds)
    disturbance_frequency_hz: 0.05
    disturbance_step_time_s: 10.0
    command_timeout_s: 0.5
    motor_cutoff_s: 3.0
    failsafe_rate_damping: 5.0
    lockstep: true
    lockstep_wait_s: 2.0
    start_wait_s: 30.0
    world_frame_id: world
/**/sim_clock:
  ros__parameters:
    rate_hz: 100.0
    real_time_factor: 1.0
    lockstep: true
    odom_topics: ["/quad1/odom"]
    lockstep_wait_s: 2.0
    duration_s: 0.0
    report_period_s: 5.0

# Chapter 2 scenario (thesis section 2.4): one vehicle, LQR tracking of
#   pd = [10(1 - cos(pi t/360)), 10 sin(pi t/180), 10 - 9 exp(-0.2 t)], psi_d = (pi/2) sin(0.1 t)
# from the all-zero initial state. m = 3.5 kg, J = diag(0.13, 0.13, 0.13) kg m^2 (the vehicle
# file quad_core/vehicles/thesis_ch2.yaml), no disturbance. The controller's nominal m and J
# are its own parameters (by default the same file's).
# Applied after the package defaults (quad_sim/config/sim.yaml, quad_control/config/lqr.yaml).
/**/sim_node:
  ros__parameters:
    vehicle: thesis_ch2            # quad_core/vehicles: its mass, inertia and limits
    initial_position_m: [0.0, 0.0, 0.0]
    initial_yaw_rad: 0.0
    physics_rate_hz: 1000.0
    publish_rate_hz: 100.0
    d1_bound_mps2: 0.0
    d2_bound_nm: 0.0
/**/controller_node:
  ros__parameters:
    controller: lqr
    control_rate_hz: 100.0
    trajectory: chapter2
    # (the nominal mass and inertia: the LQR's defaults, the thesis_ch2 vehicle file's)
/**/sim_clock:
  ros__parameters:
    rate_hz: 100.0

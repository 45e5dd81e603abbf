# Chapter 3 scenario (thesis section 3.6): one vehicle, m = 0.85 kg,
# J = diag(4.856, 4.856, 9.801)e-2 kg m^2, disturbances d1, d2 uniform in [-0.05, 0.05] (seeded),
# reference pd = [100 cos(0.05 t), 100 sin(0.05 t), 10 - 10 exp(-0.1 t)] with
# b2d = [sin(0.05 t), -cos(0.05 t), 0] (trajectory chapter3: psi_d = 0.05 t + pi).
# The controller is chosen with the parameter `controller` (robust_adaptive is the default here;
# scripts/fly_chapter3.sh --controller saturated_robust_adaptive picks Theorem 3.2).
#
# Initial state (not given by the thesis): already flying the circle at the reference's speed,
# pd'(0) = [0, 5, 1] m/s, 0.5 m short of pd(0) = [100, 0, 0] along x and 0.14 rad off its
# heading (yaw 3.0 rad against pi), level. Starting at rest instead means a 5 m/s velocity
# error, which the backstepping coupling term of (3.31) turns into demanded body rates of
# 100+ rad/s (Theorem 3.1 then peaks at 150 N m; Theorem 3.2 at 0.05 N m cannot follow).
#
# The controller knows only the bounds: m in [0.7, 1] kg (thesis), J_i in [0.03, 0.12] kg m^2
# (chosen around the true values), D1 = D2 = 0.05, Mp = 0.25 m/s^2 (max |pd''_j|), and starts
# its estimates at the middle of the bounds: 1/m from 0.85 kg, J from 0.075 kg m^2 per axis.
# M_f = 12 N and M_tau = 0.05 N m (thesis). Gains are not printed by the thesis; these are
# ours (quad_control/config/adaptive.yaml documents each).
/**/sim_node:
  ros__parameters:
    vehicle: thesis_ch3            # quad_core/vehicles: m = 0.85 kg, J as above
    initial_position_m: [99.5, 0.0, 0.0]
    initial_velocity_mps: [0.0, 5.0, 1.0]
    initial_yaw_rad: 3.0
    physics_rate_hz: 1000.0
    publish_rate_hz: 100.0
    d1_bound_mps2: 0.05
    d2_bound_nm: 0.05
    disturbance_seed: 1
    # (the rotors' limits raised above the vehicle file's 30 N and 2 N m: Theorem 3.1's law
    # has no saturation of its own, and its flight is the law's, not the rotors')
    max_thrust_n: 100.0
    max_torque_nm: 20.0
/**/controller_node:
  ros__parameters:
    controller: robust_adaptive
    control_rate_hz: 100.0
    trajectory: chapter3
    mass_kg: 0.85
    inertia_kgm2: [0.075, 0.075, 0.075]
    thrust_max_n: 12.0
/**/sim_clock:
  ros__parameters:
    rate_hz: 100.0

# Chapter 4 formation (thesis 4.5): 5 followers and a virtual leader (node 0).
# One file for the whole scenario: the topology manager reads the graphs, and the flight
# orchestrator hands every other value to the nodes as parameters.
#
# Graphs: the thesis does not print its Figure 4.2; the two default digraphs below differ and
# in each the leader reaches every agent by a directed path. Row i lists what agent i
# receives: columns [leader, agent1 .. agent5]; a_ij > 0 means agent i receives node j.
#
# graph 1:  0 -> 1 -> 2 -> 3 -> 4 -> 5        graph 2:  0 -> 2 -> 1
#           0 -> 3                                      2 -> 5 -> 4 -> 3
#                                                       0 -> 4
n: 5
switching_period_s: 1.0
graphs:
  - [[1, 0, 0, 0, 0, 0],
     [0, 1, 0, 0, 0, 0],
     [1, 0, 1, 0, 0, 0],
     [0, 0, 0, 1, 0, 0],
     [0, 0, 0, 0, 1, 0]]
  - [[0, 0, 1, 0, 0, 0],
     [1, 0, 0, 0, 0, 0],
     [0, 0, 0, 0, 1, 0],
     [1, 0, 0, 0, 0, 1],
     [0, 0, 1, 0, 0, 0]]
leader:
  trajectory: formation_leader     # p0 = [sin 2t + t/5, sin 1.5t + 2t, cos 2t], psi0 = (pi/2) sin 0.2t
  # what the leader offers and the agents exchange (docs/theory.md, correction 16):
  #   thesis   - position, velocity, yaw, yaw rate only, what (4.7) and (4.10) estimate (the
  #              laws as printed, corrections 11-12); added: between samples each receiver
  #              extrapolates its neighbours with rates it estimates itself (without it 2.9-6.4
  #              cm RMS); each follower derives its feed-forward itself (reference_derivatives)
  #   extended - also acceleration, jerk, snap, yaw acceleration, with four more sign-consensus
  #              channels (beta_acc ... beta_yaw_acc) and the bounds below (beyond the thesis)
  information: thesis
  # bounds the estimator gains must exceed (per component): |p0''| <= 4, |p0'''| <= 8,
  # |p0''''| <= 16, |p0'''''| <= 32, |psi0''| <= 0.063, |psi0'''| <= 0.0127
  accel_bound_mps2: 4.0
  jerk_bound_mps3: 8.0
  snap_bound_mps4: 16.0
  snap_rate_bound_mps5: 32.0
  yaw_accel_bound_radps2: 0.0632
  yaw_jerk_bound_radps3: 0.0127
estimator:
  rate_hz: 100.0       # exchange rate (sim time): one estimate message per agent per period
  substeps_n: 10       # Euler steps per period (1 kHz integration)
  # how fast a receiver's estimate of each neighbour's rates (difference quotient of its
  # samples, low-pass filtered) follows; used only to extrapolate within the period (thesis)
  neighbour_rate_tau_s: 0.02
  # the gains are the project's choice (the thesis prints none)
  alpha1: 3.0          # position gain of (4.7) (m/s)
  beta1: 6.0           # velocity gain of (4.7) (m/s^2), > the leader's 4 m/s^2
  alpha2: 2.0          # yaw gain of (4.10) (rad/s)
  beta2: 0.5           # yaw-rate gain of (4.10) (rad/s^2), > the leader's 0.063 rad/s^2
  beta_acc: 12.0
  beta_jerk: 24.0
  beta_snap: 48.0
  beta_yaw_acc: 0.05
initial_estimates:
  position_m: [[4, 1, 1.5], [-2, 2, 2], [-3, 3, 0.2], [1, -3, 2.5], [2, -1, 0]]
  yaw_rad: [0.5, 0.2, -0.6, 0.4, 0.7]
agents:
  initial_position_m: [[0.1, 0.2, 1.0], [0.2, 0.1, 0.9], [0.5, 0.4, 0.8], [-0.6, 0.3, 1.2],
                       [0.7, 0.5, 1.4]]
  initial_yaw_rad: [0.2, 0.3, 1.0, 0.8, 0.5]
  # d_i0: a regular pentagon of radius 1.5 m around the leader, in the horizontal plane
  offsets_m: [[1.5, 0.0, 0.0], [0.4635, 1.4266, 0.0], [-1.2135, 0.8817, 0.0],
              [-1.2135, -0.8817, 0.0], [0.4635, -1.4266, 0.0]]
vehicle:             # not given by the thesis for Chapter 4: the Chapter 3 vehicle
  # a vehicle file by name (quad_core/vehicles: thesis_ch2, thesis_ch3, crazyflie2, iris), or
  # a path; any of its numbers (mass_kg, inertia_kgm2, max_thrust_n, max_torque_nm,
  # collision_radius_m) may be given here again and win; physics: native | mujoco
  name: thesis_ch3
# controller: optional, every follower's controller parameters (as the controller node's,
# nested: lqr.q_pos -> lqr: {q_pos: ...}) over the formation defaults in code
# (quad_topology/formation_config.py FOLLOWER_DEFAULTS: LQR weights stiffer than the Chapter 2
# ones, nu bounded at 6 m/s^2; the nominal model is the vehicle above; with information:
# thesis the acceleration, jerk and snap of the estimated reference come from a Kalman
# filter on its velocity, docs/theory.md)

# The Chapter 3 disturbance study (scripts/fly_chapter3.sh --disturbances): the Chapter 2 LQR
# and both adaptive controllers, 120 s offline from the flying start, under every disturbance
# profile of the simulator (white, constant at the bound, a slow sinusoid, a step) and without
# disturbance with two delta(t) floors; the error at 60 and 120 s and the peak |torque|.
name: chapter3_disturbances
scenario: chapter3
duration_s: 120.0
axes:
  - name: case
    cases:
      - {label: white (default), set: {}}
      - {label: constant, set: {sim_node.disturbance_profile: constant}}
      - label: sinusoid 0.05 Hz
        set: {sim_node.disturbance_profile: sinusoid, sim_node.disturbance_frequency_hz: 0.05}
      - label: step at 60 s
        set: {sim_node.disturbance_profile: step, sim_node.disturbance_step_time_s: 60.0}
      - label: none, delta_floor 0.05
        set: {sim_node.d1_bound_mps2: 0.0, sim_node.d2_bound_nm: 0.0}
      - label: none, delta_floor 0.01
        set: {sim_node.d1_bound_mps2: 0.0, sim_node.d2_bound_nm: 0.0,
              controller_node.robust_adaptive.delta_floor: 0.01,
              controller_node.saturated.delta_floor: 0.01}
  - name: controller
    key: controller_node.controller
    values: [lqr, robust_adaptive, saturated_robust_adaptive]
metrics: [error_at_60s_m, error_at_120s_m, peak_abs_torque_nm]

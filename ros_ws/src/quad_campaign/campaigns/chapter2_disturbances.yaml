# Chapter 2: the LQR tracking under white disturbances of growing bounds, 5 seeds each.
name: chapter2_disturbances
scenario: chapter2
duration_s: 60.0
seed: 3
repeat: 1
axes:
  - {name: d1_bound_mps2, key: sim_node.d1_bound_mps2, values: [0.0, 0.05, 0.1, 0.2]}
  - {name: disturbance_seed, key: sim_node.disturbance_seed, values: [1, 2, 3, 4, 5]}
metrics: [max_error_after_20s_m, thrust_min_n, thrust_max_n]
success: {max_error_after_20s_m: 0.02}

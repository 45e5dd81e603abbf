# The Chapter 3 convergence maps (scripts/fly_chapter3.sh --maps --grid 4): the chapter3
# scenario offline, 120 s from the flying start, from a grid of initial position errors (0 to
# 5 m along x from pd(0) = 100 m) by initial roll errors (0 to 60 deg), for the Chapter 2 LQR
# and both adaptive controllers; each flight converged, bounded or diverged
# (quad_bringup.maps.classify). The values are quad_bringup.maps.grid(4) through
# maps.start_params (a test keeps them equal); --grid N makes the N x N grid in code.
name: chapter3_maps
scenario: chapter3
duration_s: 120.0
axes:
  - {name: controller, key: controller_node.controller,
     values: [lqr, robust_adaptive, saturated_robust_adaptive]}
  - name: initial_roll_pitch_rad
    key: sim_node.initial_roll_pitch_rad
    values:
      - [0.0, 0.0]
      - [0.3490658503988659, 0.0]
      - [0.6981317007977318, 0.0]
      - [1.0471975511965976, 0.0]
  - name: initial_position_m
    key: sim_node.initial_position_m
    values:
      - [100.0, 0.0, 0.0]
      - [98.33333333333333, 0.0, 0.0]
      - [96.66666666666667, 0.0, 0.0]
      - [95.0, 0.0, 0.0]
metrics: [convergence, final_error_m]

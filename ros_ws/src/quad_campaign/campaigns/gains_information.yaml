# The estimator's position gain alpha1 drawn in [3, 8] (beta1 and the others as the file
# has them) against the leader's information (thesis: the follower's own Kalman filter;
# extended: the leader's derivatives), 10 draws each, with random initial positions.
name: gains_information
scenario: formation
duration_s: 20.0
seed: 7
repeat: 10
axes:
  - {name: information, key: leader.information, values: [thesis, extended]}
  - {name: alpha1, key: estimator.alpha1, uniform: [3.0, 8.0]}
  - {name: initial_positions, generator: initial_box,
     options: {low: [-3.0, -3.0, -1.0], high: [3.0, 3.0, 1.0]}}
metrics: [formation_rms_m, settle_s, estimate_error_m, bound_s]
success: {formation_rms_m: 0.03, settle_s: 3.0}

# The fault matrix (scripts/fault_matrix.sh): the default formation flown once per fault as a
# node graph, the fault injected at 5 s of sim time (quad_bench.fault_matrix, ROWS).
name: fault_matrix
scenario: formation
base: null
duration_s: 20.0
runner: quad_bench.fault_matrix:fly_run
axes:
  - name: fault
    key: fault
    values: [kill clock, kill sim, kill controller, kill estimator, kill leader, kill topology,
             kill recorder, stop estimator, silent estimate, second clock, second graph, garbage]
metrics: [detected_after_wall_s, detected_after_sim_s, detected, exit, expected_exit, completed,
          t_end_s, agents, in_formation_at_end, floor, rejected, bag_lost, graph_vs_offline_m,
          as_expected]
# (a 20 s row takes 30-60 s here; a flight that hangs is stopped, a row with status timeout)
time_limit_s: 600

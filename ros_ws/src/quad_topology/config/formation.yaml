# Chapter 4 formation (thesis 4.4): 5 followers and a virtual leader (node 0).
# The thesis does not print its Figure 4.2; the two default digraphs below differ and in each
# the leader reaches every agent by a directed path. Row i lists what agent i receives:
# columns [leader, agent1 .. agent5]; a_ij > 0 means agent i receives node j.
#
# graph 1:  0 -> 1 -> 2 -> 3 -> 4 -> 5        graph 2:  0 -> 2 -> 1
#           0 -> 3                                      2 -> 5 -> 4 -> 3
#                                                        0 -> 4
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
estimator:
  rate_hz: 1000.0
  alpha1: 5.0      # position gain (m/s)
  beta1: 10.0      # velocity gain (m/s^2); must exceed the leader's acceleration bound (4)
  alpha2: 2.0      # yaw gain (rad/s)
  beta2: 0.5       # yaw-rate gain (rad/s^2); must exceed the yaw acceleration bound (0.063)
initial_estimates:
  position_m: [[4, 1, 1.5], [-2, 2, 2], [-3, 3, 0.2], [1, -3, 2.5], [2, -1, 0]]
  yaw_rad: [0.5, 0.2, -0.6, 0.4, 0.7]

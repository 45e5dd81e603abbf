# Defaults of the Chapter 3 cores of the controller node (controller: robust_adaptive or
# saturated_robust_adaptive), thesis sections 3.4-3.6. Applied after lqr.yaml.
# The thesis gives M_i = 4 (Theorem 3.1), M_f = 12 N, M_tau = 0.05 N m and the mass bounds; the
# gains k1..k5, gamma1..gamma3 and delta1 are not printed: these are ours, chosen on the
# chapter3 scenario (position poles of the linearised loop about -0.1 and -3.9 rad/s for
# Theorem 3.1; attitude faster than position for Theorem 3.2, whose torque is 60 times smaller).
# delta_floor: h(G, delta) tends to sign(G) as delta(t) = exp(-delta1 t) -> 0, and its exact
# derivative (needed by omega_d and mu') grows like 1/delta: with delta_floor = 0 (the thesis)
# the Theorem 3.1 flight reached |tau| = 1.6e5 N m at t = 113 s (docs/theory.md). 0.05 keeps
# h smooth.
/**/controller_node:
  ros__parameters:
    mass_min_kg: 0.7
    mass_max_kg: 1.0
    inertia_min_kgm2: 0.03
    inertia_max_kgm2: 0.12
    d1_bound_mps2: 0.05
    d2_bound_nm: 0.05
    accel_bound_mps2: 0.25
    torque_max_nm: 0.05
    robust_adaptive:
      m1: 4.0
      m2: 4.0
      k1: 0.1
      k2: 0.5
      k3: 8.0
      k4: 1.0
      gamma1: 0.5
      gamma2: 0.5
      delta1: 0.1
      delta_floor: 0.05
    saturated:
      m1: 0.4
      m2: 0.4
      k1: 0.1
      k2: 0.3
      k3: 2.0
      k4: 4.0
      k5: 1.0
      gamma1: 0.5
      gamma2: 1.0
      gamma3: 0.1
      delta1: 0.1
      delta_floor: 0.05
      sigma3_slope: 1.0

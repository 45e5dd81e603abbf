# Chapter 3 from rest (scripts/fly_chapter3.sh --start rest), applied after chapter3.yaml: the
# same place and heading as the flying start (0.5 m short of pd(0) along x, yaw 3.0 rad) but at
# rest, so the 5 m/s velocity error of the start has to be absorbed.
# Theorem 3.1 keeps its gains (it converges: 0.12 mm at 120 s, with the thrust clamp active
# 0.88 s and a 153 N m torque peak in the first second). Theorem 3.2, whose torque is bounded
# by 0.05 N m, diverges from rest with the flying-start gains (k1 = 0.1, k2 = 0.3); a much
# softer position loop keeps it bounded and converging: k1 = 0.01, k2 = 0.05 (docs/theory.md).
/**/sim_node:
  ros__parameters:
    initial_velocity_mps: [0.0, 0.0, 0.0]
/**/controller_node:
  ros__parameters:
    saturated:
      k1: 0.01
      k2: 0.05

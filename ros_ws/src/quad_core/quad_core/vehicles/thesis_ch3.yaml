# The Chapter 3 vehicle (thesis section 3.6), also flown by the Chapter 4 formation (the thesis
# gives no vehicle for Chapter 4): m = 0.85 kg, J = diag(4.856, 4.856, 9.801)e-2 kg m^2.
# Jx + Jy is 0.9 % below Jz, which no rigid body has (the triangle inequality of principal
# moments; MuJoCo refuses it): under MuJoCo Jx, Jy are raised in proportion
# (quad_sim.mujoco_engine.physical_inertia, docs/theory.md). Limits are the project's.
name: thesis_ch3
description: the thesis's Chapter 3 vehicle (and Chapter 4's)
sources:
  - thesis section 3.6 (mass, inertia)
  - limits the project's
mass_kg: 0.85
inertia_kgm2: [0.04856, 0.04856, 0.09801]
max_thrust_n: 30.0
max_torque_nm: 2.0
# the thesis gives no geometry: a point mass (no collision radius; the formation reports
# the vehicles' smallest separation, and checks no collision)
arm_length_m: null
collision_radius_m: null

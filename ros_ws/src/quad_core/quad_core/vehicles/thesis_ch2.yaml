# The Chapter 2 vehicle (thesis section 2.4): m = 3.5 kg, J = diag(0.13, 0.13, 0.13) kg m^2.
# The thesis gives no rotor limits: those below are the project's, far above what the
# Chapter 2 flight asks.
name: thesis_ch2
description: the thesis's Chapter 2 vehicle
sources:
  - thesis section 2.4 (mass, inertia)
  - limits the project's
mass_kg: 3.5
inertia_kgm2: [0.13, 0.13, 0.13]
max_thrust_n: 200.0
max_torque_nm: 20.0
# the thesis gives no geometry: a point mass (no collision radius; the formation reports
# the vehicles' smallest separation, and checks no collision)
arm_length_m: null
collision_radius_m: null

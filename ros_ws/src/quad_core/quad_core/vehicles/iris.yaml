# A 1.5 kg class quadrotor: the 3DR Iris of PX4's Gazebo SITL (models/iris/iris.sdf): base
# mass 1.5 kg, inertia diag(0.029125, 0.029125, 0.055225) kg m^2, motorConstant 5.84e-6
# N/(rad/s)^2, maxRotVelocity 1100 rad/s (7.07 N per rotor, 28.3 N in all), momentConstant
# 0.06, rotor arms 0.13 m (x) and 0.22 m (y). Torque: roll 2 x 7.07 x 0.22 = 3.1, pitch
# 2 x 7.07 x 0.13 = 1.8, yaw 2 x 0.06 x 7.07 = 0.85 N m; one limit per axis here, the
# smallest. Collision radius: the longer arm plus the rotor radius (0.128 m).
name: iris
description: 3DR Iris, PX4 Gazebo SITL (1.5 kg class)
sources: [PX4 sitl_gazebo models/iris/iris.sdf]
mass_kg: 1.5
inertia_kgm2: [0.029125, 0.029125, 0.055225]
max_thrust_n: 28.3
max_torque_nm: 0.85
arm_length_m: 0.22
collision_radius_m: 0.35

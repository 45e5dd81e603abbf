# Bitcraze Crazyflie 2 (27 g). Mass and inertia: Bitcraze's datasheet and the system
# identification of Landry (MIT, 2015), as MuJoCo Menagerie's bitcraze_crazyflie_2 sets them
# (mass 0.027, diaginertia 2.3951e-5 2.3951e-5 3.2347e-5). Limits from gym-pybullet-drones'
# assets/cf2x.urdf (arm 0.0397 m, kf 3.16e-10 N/rpm^2, km 7.94e-12 N m/rpm^2, thrust2weight
# 2.25): largest thrust 2.25 m g = 0.596 N, 0.149 N per rotor; roll and pitch torque
# 2 arm (T/4) / sqrt(2) = 8.4e-3 N m, yaw torque 2 (km/kf) (T/4) = 7.5e-3 N m; one limit per
# axis here, the smallest. Collision radius: arm plus propeller radius (2.31e-2 m).
name: crazyflie2
description: Bitcraze Crazyflie 2 (27 g)
sources:
  - Bitcraze Crazyflie 2 datasheet (mass)
  - Landry 2015, MIT system identification, via MuJoCo Menagerie bitcraze_crazyflie_2 (inertia)
  - gym-pybullet-drones assets/cf2x.urdf (arm, kf, km, thrust2weight)
mass_kg: 0.027
inertia_kgm2: [2.3951e-5, 2.3951e-5, 3.2347e-5]
max_thrust_n: 0.596
max_torque_nm: 0.0075
arm_length_m: 0.0397
collision_radius_m: 0.063

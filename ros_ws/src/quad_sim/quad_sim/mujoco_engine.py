"""
The same vehicle in MuJoCo, a physics engine nobody here wrote (no ROS imports).

``physics: mujoco`` (a ``sim_node`` parameter, so the offline twin takes it too) integrates
the vehicle with MuJoCo (``mujoco`` on PyPI, package ``mujoco-core``) instead of the project's
RK4 (:func:`quad_sim.dynamics.rk4_step`): a free body with the vehicle's mass and diagonal
inertia, its wrench applied in the body frame at the centre of mass through four actuators on
a site there (thrust along body z, torque about body x, y, z), gravity along world -z, MuJoCo's
RK4 at the simulator's physics step. The torque disturbance d2 (body frame) is
added to the torque actuators, the force disturbance d1 (world frame, per unit mass) applied as
``xfrc_applied`` at the centre of mass. The state maps one to one: MuJoCo's free-joint
``qpos`` is position and quaternion (scalar first), ``qvel`` the world-frame linear and the
body-frame angular velocity, the layout of the simulator's 13-vector. With ``ground`` on, a
plane and a contact sphere per vehicle (:func:`mjcf`) make a vehicle that reaches the ground
land or crash on it instead of flying through; without it there is no geometry and no contact.

Measured (``test_mujoco_engine.py``, the test's bound 1e-9): over 10 s of varied wrenches at
1 kHz (hover, climbs, the thrust cut, torques that tilt the vehicle past 60 degrees), with
disturbances, MuJoCo and the native model agree within 8e-13 m and 5e-14 rad for the Chapter
2 vehicle and 5e-12 m and 3e-13 rad for the Chapter 3/4 one: the native model's signs, frames
and gyroscopic term are what an independent engine computes.

MuJoCo refuses an inertia no rigid body can have: every diagonal element must be at most the
sum of the other two. The Chapter 3/4 vehicle, diag(0.04856, 0.04856, 0.09801) kg m^2, has
Jz 0.9 % above Jx + Jy (docs/theory.md); :func:`physical_inertia` raises Jx and Jy to meet it
(the nearest physical body with the same Jz).
"""

import numpy as np

from quad_core.state import GRAVITY

#: the engines of the ``physics`` parameter
PHYSICS = ('native', 'mujoco')

_MJCF = """<mujoco model="quadrotor">
  <option timestep="%(dt)r" integrator="RK4" gravity="0 0 %(g)r"/>
  <worldbody>%(ground)s
    <body name="vehicle">
      <freejoint name="free"/>
      <inertial pos="0 0 0" mass="%(mass)r" diaginertia="%(jx)r %(jy)r %(jz)r"/>
      <site name="com"/>%(shell)s
    </body>
  </worldbody>
  <actuator>
    <general name="thrust" site="com" gear="0 0 1 0 0 0"/>
    <general name="tau_x" site="com" gear="0 0 0 1 0 0"/>
    <general name="tau_y" site="com" gear="0 0 0 0 1 0"/>
    <general name="tau_z" site="com" gear="0 0 0 0 0 1"/>
  </actuator>
</mujoco>
"""


def physical_inertia(inertia):
    """
    Return the nearest diagonal inertia a rigid body can have (each element <= the others' sum).

    An element above the sum of the other two (the thesis's Jz) is kept, and the other two are
    raised in proportion until they sum to it; a physical inertia comes back unchanged.

    :param inertia: diagonal (3).
    :returns: (tuple of 3 floats, bool: whether it changed).
    """
    j = [float(x) for x in inertia]
    k = int(np.argmax(j))
    others = [i for i in range(3) if i != k]
    s = j[others[0]] + j[others[1]]
    if j[k] <= s:
        return tuple(j), False
    for i in others:
        j[i] *= j[k] / s
    return tuple(j), True


#: the contact sphere of a vehicle whose file gives no collision radius (m)
POINT_CONTACT_RADIUS_M = 0.05


def mjcf(mass, inertia, dt, ground_z=None, radius=None):
    """
    Return the vehicle's MJCF model.

    Without a ground there is no geometry and no contact. With one, a plane lies so that the
    vehicle's centre rests at ``ground_z`` when its contact sphere (``radius``, else
    :data:`POINT_CONTACT_RADIUS_M`; no mass: the inertial is the vehicle's) touches it.

    :param mass: kg.
    :param inertia: diagonal (kg m^2), physical (:func:`physical_inertia`).
    :param dt: physics step (s).
    :param ground_z: the ground's z (m), or None: no ground.
    :param radius: the vehicle's collision radius (m), or None.
    :returns: str (XML).
    """
    ground = shell = ''
    if ground_z is not None:
        r = float(radius or POINT_CONTACT_RADIUS_M)
        ground = ('\n    <geom name="ground" type="plane" size="0 0 1" pos="0 0 %r"/>'
                  % (float(ground_z) - r))
        shell = '\n      <geom name="shell" type="sphere" size="%r" mass="0"/>' % r
    return _MJCF % {'dt': float(dt), 'g': -GRAVITY, 'mass': float(mass),
                    'jx': float(inertia[0]), 'jy': float(inertia[1]), 'jz': float(inertia[2]),
                    'ground': ground, 'shell': shell}


class MujocoEngine:
    """
    MuJoCo stepping of one vehicle: the native integrator's call, MuJoCo inside.

    :param mass: kg.
    :param inertia: diagonal (kg m^2); an unphysical one is made physical
        (:func:`physical_inertia`, :attr:`inertia` is what MuJoCo flies).
    :param dt: physics step (s).
    :param ground_z: a ground plane's z (m; the vehicle's centre when it rests on it), or
        None: no ground, no contact.
    :param radius: the vehicle's collision radius (m), or None (:func:`mjcf`).
    :raises ImportError: naming the package when MuJoCo is not installed.
    """

    def __init__(self, mass, inertia, dt, ground_z=None, radius=None):
        try:
            import mujoco
        except ImportError as exc:
            raise ImportError('physics mujoco needs MuJoCo: pip install mujoco-core (pinned in '
                              'requirements.txt; scripts/setup.sh installs it): %s' % exc)
        self._mj = mujoco
        self.mass = float(mass)
        self.inertia, self.inertia_changed = physical_inertia(inertia)
        self.model = mujoco.MjModel.from_xml_string(mjcf(self.mass, self.inertia, dt,
                                                         ground_z, radius))
        self.data = mujoco.MjData(self.model)
        self._body = self.model.body('vehicle').id

    def step(self, x, thrust, tau, d1, d2, steps=1):
        """
        Advance the 13-vector state ``steps`` physics steps with the inputs held.

        :param x: state (position, world velocity, quaternion wxyz, body rates).
        :param thrust: N.
        :param tau: body torque (N m).
        :param d1: force disturbance per unit mass, world frame (m/s^2).
        :param d2: torque disturbance, body frame (N m).
        :param steps: physics steps.
        :returns: the new state (13-vector), the quaternion normalised as the native model's.
        """
        d, x = self.data, np.asarray(x, dtype=float)
        d.qpos[0:3], d.qpos[3:7] = x[0:3], x[6:10]
        d.qvel[0:3], d.qvel[3:6] = x[3:6], x[10:13]
        d.ctrl[0] = thrust
        d.ctrl[1:4] = np.asarray(tau, dtype=float) + np.asarray(d2, dtype=float)
        d.xfrc_applied[self._body, 0:3] = self.mass * np.asarray(d1, dtype=float)
        self._mj.mj_step(self.model, d, int(steps))
        out = np.empty(13)
        out[0:3], out[6:10] = d.qpos[0:3], d.qpos[3:7]
        out[3:6], out[10:13] = d.qvel[0:3], d.qvel[3:6]
        out[6:10] /= np.linalg.norm(out[6:10])
        return out

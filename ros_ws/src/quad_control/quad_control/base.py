"""The interface every controller core implements (no ROS imports)."""

from dataclasses import dataclass, field

import numpy as np

#: every limit a core may report in ``ControlOutput.limits``
LIMITS = ('thrust_min', 'thrust_max', 'tilt', 'torque_saturation', 'mass_projection',
          'inertia_projection', 'virtual_input')

#: the ``info`` entries of the adaptive cores that go on the diagnostics topic, in order
DIAG_KEYS = ('inv_mass_est', 'inertia_est', 'inv_inertia_est', 'pi_est', 'q_err', 'q_aux',
             'tau_d')


@dataclass
class ControlOutput:
    """
    One control step's result.

    :param thrust: collective thrust along body z (N).
    :param torque: body torque (N m).
    :param limits: names of the limits that were active in this step.
    :param info: controller-specific diagnostics (arrays or floats).
    """

    thrust: float
    torque: np.ndarray
    limits: tuple = ()
    info: dict = field(default_factory=dict)


class Controller:
    """
    Base class: ``compute(t, state, ref)`` returns a :class:`ControlOutput`.

    ``state`` is a :class:`quad_core.state.QuadState`, ``ref`` a
    :class:`quad_core.trajectories.RefSample`. Controllers with internal states integrate them
    between consecutive calls.
    """

    name = 'base'

    def reset(self):
        """Forget internal state (adaptive estimates, filters)."""

    def compute(self, t, state, ref):
        """
        Return the command for the state at time ``t``.

        :param t: time in s.
        :param state: QuadState.
        :param ref: RefSample.
        :returns: ControlOutput.
        """
        raise NotImplementedError


def diagnostics_labels(info):
    """
    Return the labels of the diagnostics array for a core's ``info``.

    :param info: ``ControlOutput.info`` of an adaptive core.
    :returns: list of str: ``t_s``, the estimates (``_x.._z``, quaternions ``_w.._z``), the
        error quaternion, then ``limit_<name>`` per :data:`LIMITS`.
    """
    labels = ['t_s']
    for key in DIAG_KEYS:
        if key in info:
            n = np.size(info[key])
            labels += [key] if n == 1 else ['%s_%s' % (key, c) for c in 'wxyz'[4 - n:]]
    return labels + ['limit_' + name for name in LIMITS]


def diagnostics_values(t_s, out):
    """
    Return the diagnostics array of one step, in the order of :func:`diagnostics_labels`.

    :param t_s: time of the step (s).
    :param out: ControlOutput.
    :returns: list of floats (limit flags 0 or 1).
    """
    values = [float(t_s)]
    for key in DIAG_KEYS:
        if key in out.info:
            values += [float(v) for v in np.atleast_1d(out.info[key])]
    return values + [1.0 if name in out.limits else 0.0 for name in LIMITS]

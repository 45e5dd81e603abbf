"""The interface every controller core implements (no ROS imports)."""

from dataclasses import dataclass, field

import numpy as np


@dataclass
class ControlOutput:
    """One control step's result.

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
    """Base class: ``compute(t, state, ref)`` returns a :class:`ControlOutput`.

    ``state`` is a :class:`quad_core.state.QuadState`, ``ref`` a
    :class:`quad_core.trajectories.RefSample`. Controllers with internal states integrate them
    between consecutive calls.
    """

    name = 'base'

    def reset(self):
        """Forget internal state (adaptive estimates, filters)."""

    def compute(self, t, state, ref):
        """Return the command for the state at time ``t``.

        :param t: time in s.
        :param state: QuadState.
        :param ref: RefSample.
        :returns: ControlOutput.
        """
        raise NotImplementedError

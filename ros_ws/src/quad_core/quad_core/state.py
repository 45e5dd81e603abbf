"""The vehicle state shared by the simulator, the controllers and the messages (no ROS)."""

from dataclasses import dataclass, field

import numpy as np

GRAVITY = 9.81  # m/s^2 (docs/theory.md, Model)


@dataclass
class QuadState:
    """
    Full state of one vehicle.

    :param p: position (m), world ENU.
    :param v: velocity (m/s), world.
    :param q: attitude quaternion (w, x, y, z), body (FLU) to world.
    :param w: body angular velocity (rad/s).
    """

    p: np.ndarray = field(default_factory=lambda: np.zeros(3))
    v: np.ndarray = field(default_factory=lambda: np.zeros(3))
    q: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    w: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def to_vector(self):
        """
        Return the 13-vector ``[p, v, q, w]``.

        :returns: numpy array.
        """
        return np.concatenate([self.p, self.v, self.q, self.w])

    @staticmethod
    def from_vector(x):
        """
        Build a state from a 13-vector.

        :param x: ``[p, v, q, w]``.
        :returns: QuadState.
        """
        x = np.asarray(x, dtype=float)
        return QuadState(x[0:3].copy(), x[3:6].copy(), x[6:10].copy(), x[10:13].copy())

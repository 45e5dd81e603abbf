"""
What ``/formation/markers`` shows (pure: no rclpy; the node turns it into a MarkerArray).

One scene of the formation at an instant, as a list of :class:`Shape`: each vehicle as an
arrow along its body x axis (colour per agent), the leader as a white sphere, each agent's
estimate of the leader as a small sphere of the agent's colour, the current digraph as one
arrow per edge from sender to receiver (the leader's edges from the leader), the desired
formation polygon (leader position plus the offsets), and each vehicle's trail over the last
``trail_s`` seconds; and each agent's formation and estimate errors (:meth:`errors`, for
the live view's plots).
"""

from collections import deque
from dataclasses import dataclass, field

import numpy as np

#: one colour per agent (RGB, 0-1), repeated for more agents
PALETTE = ((0.12, 0.47, 0.71), (1.0, 0.5, 0.05), (0.17, 0.63, 0.17), (0.84, 0.15, 0.16),
           (0.58, 0.4, 0.74), (0.55, 0.34, 0.29), (0.89, 0.47, 0.76), (0.5, 0.5, 0.5),
           (0.74, 0.74, 0.13), (0.09, 0.75, 0.81))
WHITE = (1.0, 1.0, 1.0)
#: a trail keeps a point every 0.1 s of sim time
TRAIL_STEP_NS = 100_000_000


def colour(i):
    """Return the colour of agent ``i`` (i >= 1; 0 is the leader)."""
    return WHITE if i == 0 else PALETTE[(i - 1) % len(PALETTE)]


@dataclass
class Shape:
    """
    One marker.

    :param ns: marker namespace (``vehicles``, ``leader``, ``estimates``, ``graph``,
        ``formation``, ``trails``).
    :param id: id within the namespace.
    :param kind: ``arrow`` (from ``points[0]`` to ``points[1]``), ``sphere`` (at
        ``points[0]``) or ``line_strip``.
    :param points: list of 3-vectors (world frame, m).
    :param rgb: colour.
    :param scale: (x, y, z) as visualization_msgs/Marker reads it for the kind.
    """

    ns: str
    id: int
    kind: str
    points: list
    rgb: tuple
    scale: tuple = (0.05, 0.1, 0.1)
    alpha: float = 1.0
    extra: dict = field(default_factory=dict)


class FormationScene:
    """
    The newest state of everything the markers show.

    :param n: number of agents.
    :param offsets: (n, 3) desired offsets from the leader (m).
    :param trail_s: length of the trails (sim s).
    :param arrow_m: length of a vehicle's body-axis arrow (m).
    """

    def __init__(self, n, offsets, trail_s=5.0, arrow_m=0.4):
        self.n = int(n)
        self.offsets = np.asarray(offsets, dtype=float).reshape(self.n, 3)
        self.trail_ns = int(round(trail_s * 1e9))
        self.arrow_m = float(arrow_m)
        self.pose = {}          # agent -> (position, body x axis)
        self.trails = {i: deque() for i in range(1, self.n + 1)}
        self.leader = None
        self.estimates = {}
        self.adjacency = None

    def vehicle(self, i, t_ns, position, rotation):
        """
        Take vehicle ``i``'s pose.

        :param i: agent (1-based).
        :param t_ns: its stamp (ns).
        :param position: 3-vector (m).
        :param rotation: 3x3 body-to-world rotation.
        """
        p = np.asarray(position, dtype=float)
        self.pose[i] = (p, np.asarray(rotation, dtype=float)[:, 0])
        trail = self.trails[i]
        if trail and t_ns - trail[-1][0] < TRAIL_STEP_NS:
            return
        trail.append((int(t_ns), p))
        while trail and trail[0][0] < t_ns - self.trail_ns:
            trail.popleft()

    def leader_at(self, position):
        """Take the leader's position (m)."""
        self.leader = np.asarray(position, dtype=float)

    def estimate(self, i, position):
        """Take agent ``i``'s estimate of the leader's position (m)."""
        self.estimates[i] = np.asarray(position, dtype=float)

    def graph(self, adjacency):
        """Take the current digraph, (n, n + 1): ``A[i-1, j] > 0``: i receives from j."""
        self.adjacency = np.asarray(adjacency, dtype=float)

    def _where(self, j):
        if j == 0:
            return self.leader
        return self.pose[j][0] if j in self.pose else None

    def shapes(self):
        """
        Return the scene as a list of markers (what is not known yet is left out).

        :returns: list of :class:`Shape`.
        """
        out = []
        for i, (p, x_axis) in sorted(self.pose.items()):
            out.append(Shape('vehicles', i, 'arrow', [p, p + self.arrow_m * x_axis],
                             colour(i), (0.06, 0.12, 0.12)))
        if self.leader is not None:
            out.append(Shape('leader', 0, 'sphere', [self.leader], WHITE, (0.2, 0.2, 0.2)))
            corners = [self.leader + d for d in self.offsets]
            out.append(Shape('formation', 0, 'line_strip', corners + corners[:1],
                             (0.6, 0.6, 0.6), (0.02, 0.0, 0.0), 0.6))
        for i, e in sorted(self.estimates.items()):
            out.append(Shape('estimates', i, 'sphere', [e], colour(i), (0.1, 0.1, 0.1), 0.8))
        if self.adjacency is not None:
            k = 0
            for i in range(1, self.n + 1):
                for j in range(self.n + 1):
                    if self.adjacency[i - 1, j] > 0.0:
                        a, b = self._where(j), self._where(i)
                        if a is not None and b is not None:
                            out.append(Shape('graph', k, 'arrow', [a, b], colour(j),
                                             (0.02, 0.06, 0.08), 0.7))
                            k += 1
        for i, trail in sorted(self.trails.items()):
            if len(trail) > 1:
                out.append(Shape('trails', i, 'line_strip', [p for _, p in trail], colour(i),
                                 (0.015, 0.0, 0.0), 0.5))
        return out

    def errors(self):
        """
        Return each agent's formation error and estimate error (m; NaN while unknown).

        Formation error: distance of the vehicle from the leader's position plus its offset;
        estimate error: distance of its estimate from the leader's position (each from the
        newest samples, which may be a period apart).

        :returns: (formation errors, estimate errors), arrays of n.
        """
        form = np.full(self.n, np.nan)
        est = np.full(self.n, np.nan)
        if self.leader is not None:
            for i in range(1, self.n + 1):
                if i in self.pose:
                    form[i - 1] = np.linalg.norm(self.pose[i][0] - self.leader
                                                 - self.offsets[i - 1])
                if i in self.estimates:
                    est[i - 1] = np.linalg.norm(self.estimates[i] - self.leader)
        return form, est

    def edges(self):
        """Return the current digraph's edges as (sender, receiver), or []."""
        if self.adjacency is None:
            return []
        return [(j, i) for i in range(1, self.n + 1) for j in range(self.n + 1)
                if self.adjacency[i - 1, j] > 0.0]

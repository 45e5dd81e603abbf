"""
Observers of a running graph (:class:`quad_bringup.harness.Observer`): progress and samples.

* :class:`VehicleObserver`: one vehicle's odometry and commands, by stamp (Chapter 2 and 3
  flights, the benchmark's latency, the integration tests);
* :class:`FormationObserver`: the formation's newest odometry, estimates, leader samples and
  graph, for the progress line (worst estimation and formation error).
"""

import struct
import time

import numpy as np
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory

from quad_core import names
from quad_core.msgs import odometry_to_state, reference_from_msg, wrench_to_command
from quad_core.qos import COMMAND_QOS, ESTIMATE_QOS, LATCHED_QOS, STATE_QOS
from quad_core.rotations import quat_yaw

from .harness import Observer


class VehicleObserver(Observer):
    """
    Records odometry and commands of one vehicle.

    :param namespace: vehicle namespace, e.g. ``/quad1``.
    :param reference: optional trajectory (``sample(t)``) for the progress line's error.
    :param progress_period_s: sim seconds between progress lines.
    """

    def __init__(self, namespace='/quad1', reference=None, progress_period_s=5.0):
        self.namespace = namespace
        self.reference = reference
        self.progress_period_s = progress_period_s
        self.odom, self.cmd = {}, {}
        self.rx_odom, self.rx_cmd = {}, {}

    def attach(self, node):
        """Subscribe to the vehicle's odometry and commands."""
        return [node.create_subscription(Odometry, self.namespace + '/' + names.ODOM,
                                         self.on_odom, STATE_QOS),
                node.create_subscription(WrenchStamped, self.namespace + '/' + names.CMD_WRENCH,
                                         self.on_cmd, COMMAND_QOS)]

    def on_odom(self, msg):
        """Keep the state at its stamp."""
        parsed = odometry_to_state(msg)
        if parsed is not None:
            self.odom[parsed[0]] = parsed[1]
            self.rx_odom.setdefault(parsed[0], time.perf_counter())

    def on_cmd(self, msg):
        """Keep the command at its stamp."""
        t_ns, f, tau = wrench_to_command(msg)
        self.cmd[t_ns] = (f, tau)
        self.rx_cmd.setdefault(t_ns, time.perf_counter())

    @property
    def t_ns(self):
        """Newest odometry stamp."""
        return max(self.odom) if self.odom else None

    def progress(self, t_s, rtf):
        """Sim time, real-time factor and position error."""
        line = '  sim t=%6.2f s  real-time factor %.2f' % (t_s, rtf)
        if self.reference is not None:
            t_ns = self.t_ns
            err = float(np.linalg.norm(self.odom[t_ns].p - self.reference.sample(t_s).p))
            line += '  position error %.3g m' % err
        return line

    def complete(self, end_ns):
        """Return whether the command of the final state has arrived."""
        return end_ns in self.cmd

    def latencies_ms(self):
        """
        Return, per stamp, the wall time from receiving the state to receiving its command.

        :returns: numpy array in ms.
        """
        keys = sorted(set(self.rx_odom) & set(self.rx_cmd))
        return np.array([self.rx_cmd[k] - self.rx_odom[k] for k in keys]) * 1e3

    def arrays(self):
        """Return (t, p, psi, thrust) over the stamps that have both state and command."""
        stamps = sorted(set(self.odom) & set(self.cmd))
        t = np.array(stamps) * 1e-9
        p = np.array([self.odom[s].p for s in stamps])
        q = np.array([self.odom[s].q for s in stamps])
        psi = quat_yaw(q)
        thrust = np.array([self.cmd[s][0] for s in stamps])
        return t, p, psi, thrust

    def torques(self):
        """Return the commanded torques, one row per stamp of :meth:`arrays`."""
        stamps = sorted(set(self.odom) & set(self.cmd))
        return np.array([self.cmd[s][1] for s in stamps])


def _stamp_ns(data):
    """Return the header stamp of a serialized message that opens with a std_msgs/Header."""
    sec, nsec = struct.unpack_from('<iI', data, 4)     # after the 4-byte CDR encapsulation
    return sec * 1_000_000_000 + nsec


class FormationObserver(Observer):
    """
    Watches the formation for the progress line, cheaply.

    It subscribes to the serialized messages (``raw=True``) and reads only their header stamps
    (the newest sim time, and when every vehicle's final state has arrived); a message is
    deserialised only when a progress line is printed, once per second of sim time: the
    newest odometry and estimate of each agent and the leader's sample of the same stamp.

    :param n: number of agents.
    :param offsets: d_i0, (n, 3).
    """

    progress_period_s = 1.0

    def __init__(self, n, offsets):
        self.n, self.offsets = n, np.asarray(offsets)
        self.odom_raw = [None] * n
        self.est_raw = [None] * n
        self.odom_ns = [None] * n
        self.leader_raw = {}
        self.graph = None
        self._t_ns = None

    def attach(self, node):
        """Subscribe to the leader, every odometry and estimate, and the current graph."""
        subs = [node.create_subscription(JointTrajectory, names.LEADER_STATE, self.on_leader,
                                         ESTIMATE_QOS, raw=True)]
        for i in range(self.n):
            subs.append(node.create_subscription(
                Odometry, names.agent_topic(i + 1, names.ODOM), self._odom(i), STATE_QOS,
                raw=True))
            subs.append(node.create_subscription(
                JointTrajectory, names.agent_topic(i + 1, names.ESTIMATE), self._est(i),
                ESTIMATE_QOS, raw=True))
        node.create_subscription(String, names.TOPOLOGY_CURRENT, self.on_graph, LATCHED_QOS)
        return subs

    @property
    def t_ns(self):
        """Newest odometry stamp."""
        return self._t_ns

    def on_leader(self, data):
        """Keep the recent serialized leader samples by stamp."""
        self.leader_raw[_stamp_ns(data)] = data
        if len(self.leader_raw) > 300:
            del self.leader_raw[min(self.leader_raw)]

    def on_graph(self, msg):
        """Keep the current graph index."""
        self.graph = names.decode_current(msg.data)[0]

    def _odom(self, i):
        def cb(data):
            t = _stamp_ns(data)
            if self.odom_ns[i] is None or t >= self.odom_ns[i]:
                self.odom_ns[i], self.odom_raw[i] = t, data
                self._t_ns = t if self._t_ns is None else max(self._t_ns, t)
        return cb

    def _est(self, i):
        def cb(data):
            self.est_raw[i] = data
        return cb

    def complete(self, end_ns):
        """Return whether every vehicle's final state has arrived."""
        return all(t is not None and t >= end_ns for t in self.odom_ns)

    def errors(self):
        """Return (worst estimation error, worst formation error) at the newest samples."""
        est_err, form_err = 0.0, 0.0
        leader = {}

        def leader_at(t):
            if t not in leader and t in self.leader_raw:
                parsed = reference_from_msg(deserialize_message(self.leader_raw[t],
                                                                JointTrajectory))
                leader[t] = parsed[1].p if parsed else None
            return leader.get(t)
        for i in range(self.n):
            if self.est_raw[i] is not None:
                parsed = reference_from_msg(deserialize_message(self.est_raw[i],
                                                                JointTrajectory))
                p0 = leader_at(parsed[0]) if parsed else None
                if p0 is not None:
                    est_err = max(est_err, float(np.linalg.norm(parsed[1].p - p0)))
            if self.odom_raw[i] is not None:
                parsed = odometry_to_state(deserialize_message(self.odom_raw[i], Odometry))
                p0 = leader_at(parsed[0]) if parsed else None
                if p0 is not None:
                    form_err = max(form_err, float(np.linalg.norm(
                        parsed[1].p - p0 - self.offsets[i])))
        return est_err, form_err

    def progress(self, t_s, rtf):
        """Sim time, real-time factor, worst errors and the current graph."""
        e_est, e_form = self.errors()
        return ('  sim t=%6.2f s  rtf %.2f  worst estimate error %.3f m  worst formation '
                'error %.3f m  graph %s' % (t_s, rtf, e_est, e_form, self.graph))

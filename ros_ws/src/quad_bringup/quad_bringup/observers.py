"""
Observers of a running graph (:class:`quad_bringup.run_loop.Observer`): progress and samples.

* :class:`VehicleObserver`: one vehicle's odometry and commands, by stamp (Chapter 2 and 3
  flights, the benchmark's latency, the integration tests);
* :class:`FormationObserver`: the formation's newest odometry, estimates, leader samples and
  graph, for the progress line (worst estimation and formation error).
"""

import time

import numpy as np
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory

from quad_core import names
from quad_core.msgs import (header_stamp_ns, ns_to_stamp, odometry_to_state,
                            reference_from_msg, wrench_to_command)
from quad_core.qos import CLOCK_QOS, COMMAND_QOS, LATCHED_QOS, STATE_QOS, STATUS_QOS
from quad_core.rotations import quat_yaw

from .cli import format_rtf
from .run_loop import Observer


class VehicleObserver(Observer):
    """
    Records odometry and commands of one vehicle.

    :param namespace: vehicle namespace, e.g. ``/quad1``.
    :param reference: optional trajectory (``sample(t)``) for the progress line's error.
    :param progress_period_s: sim seconds between progress lines.
    :param ack: acknowledge each state taken on :data:`quad_core.names.HARNESS_ACK` (the
        lock-step clock of :func:`quad_bringup.graph.single_vehicle_graph` waits for it).
    """

    def __init__(self, namespace='/quad1', reference=None, progress_period_s=5.0, ack=False):
        self.namespace = namespace
        self.ack = ack
        self.ack_pub = None
        self.ack_msg = ClockMsg()
        self.reference = reference
        self.progress_period_s = progress_period_s
        self.odom, self.cmd = {}, {}
        self.rx_odom, self.rx_cmd = {}, {}

    def attach(self, node):
        """Subscribe to the vehicle's odometry and commands (and acknowledge the states)."""
        if self.ack:
            self.ack_pub = node.create_publisher(ClockMsg, names.HARNESS_ACK, STATE_QOS)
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
            if self.ack_pub is not None:
                ns_to_stamp(parsed[0], self.ack_msg.clock)
                self.ack_pub.publish(self.ack_msg)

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
        line = '  sim t=%6.2f s  real-time factor %s' % (t_s, format_rtf(rtf))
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


class FormationObserver(Observer):
    """
    Watches the formation for the progress line, cheaply.

    The newest sim time comes from ``/clock`` (serialized, only the stamp is read). The errors
    come from the recorder's snapshots (:data:`quad_core.names.SNAPSHOT_PREFIX`): once per
    second of sim time the recorder republishes the odometry and estimate of every agent and
    the leader's sample, all stamped at that second, so the observer takes a handful of
    messages per second instead of every 100 Hz topic, and every line compares samples of one
    stamp. Without a recorder (``snapshots=False``) it subscribes to the topics themselves.

    :param n: number of agents.
    :param offsets: d_i0, (n, 3).
    :param snapshots: read the recorder's snapshots (the graph records with
        ``snapshot_topics``, :func:`quad_bringup.graph.formation_graph`).
    """

    progress_period_s = 1.0

    def __init__(self, n, offsets, snapshots=True):
        self.n, self.offsets = n, np.asarray(offsets)
        self.snapshots = snapshots
        self.odom_raw = [{} for _ in range(n)]      # stamp -> serialized, recent only
        self.est_raw = [{} for _ in range(n)]
        self.odom_ns = [None] * n
        self.cmd_ns = [None] * n
        self.leader_raw = {}
        self.graph = None
        self._t_ns = None
        self.no_odom = set()        # agents (0-based) whose odometry stopped (a node died)
        self.no_est = set()         # ... whose estimate stopped
        self.no_cmd = set()         # ... whose commands stopped
        self.no_leader = False      # the leader's node died

    def _topic(self, topic):
        return names.snapshot_topic(topic) if self.snapshots else topic

    def attach(self, node):
        """
        Subscribe to the snapshots (or topics), ``/clock`` and the current graph.

        The commands are followed only by stamp, for :meth:`complete`.
        """
        qos = STATUS_QOS if self.snapshots else STATE_QOS
        subs = [node.create_subscription(JointTrajectory, self._topic(names.LEADER_STATE),
                                         self.on_leader, qos, raw=True)]
        for i in range(self.n):
            subs.append(node.create_subscription(
                Odometry, self._topic(names.agent_topic(i + 1, names.ODOM)), self._odom(i), qos,
                raw=True))
            subs.append(node.create_subscription(
                JointTrajectory, self._topic(names.agent_topic(i + 1, names.ESTIMATE)),
                self._est(i), qos, raw=True))
            subs.append(node.create_subscription(
                WrenchStamped, self._topic(names.agent_topic(i + 1, names.CMD_WRENCH)),
                self._cmd(i), qos if self.snapshots else COMMAND_QOS, raw=True))
        node.create_subscription(String, names.TOPOLOGY_CURRENT, self.on_graph, LATCHED_QOS)
        node.create_subscription(ClockMsg, names.CLOCK, self.on_clock, CLOCK_QOS, raw=True)
        return subs

    @property
    def t_ns(self):
        """Newest ``/clock`` tick."""
        return self._t_ns

    def on_clock(self, data):
        """Keep the newest tick (the stamp opens the serialized rosgraph_msgs/Clock)."""
        t = header_stamp_ns(data)
        if self._t_ns is None or t > self._t_ns:
            self._t_ns = t

    @staticmethod
    def _keep(store, data):
        t = header_stamp_ns(data)
        store[t] = data
        if len(store) > 300:
            del store[min(store)]
        return t

    def on_leader(self, data):
        """Keep the recent serialized leader samples by stamp."""
        self._keep(self.leader_raw, data)

    def on_graph(self, msg):
        """Keep the current graph index."""
        self.graph = names.decode_current(msg.data)[0]

    def _odom(self, i):
        def cb(data):
            t = self._keep(self.odom_raw[i], data)
            if self.odom_ns[i] is None or t > self.odom_ns[i]:
                self.odom_ns[i] = t
        return cb

    def _cmd(self, i):
        def cb(data):
            t = header_stamp_ns(data)
            if self.cmd_ns[i] is None or t > self.cmd_ns[i]:
                self.cmd_ns[i] = t
        return cb

    def _est(self, i):
        def cb(data):
            self._keep(self.est_raw[i], data)
        return cb

    def node_gone(self, spec):
        """
        Leave an agent whose node died out of the progress line and of :meth:`complete`.

        :param spec: the dead process's NodeSpec.
        """
        if spec.role == 'leader':
            self.no_leader = True
        for left_out in self._streams_of(spec):
            left_out.add(spec.agent - 1)

    def _streams_of(self, spec):
        """Return the left-out sets of the streams a process's death stops."""
        if not spec.agent:
            return []
        return [s for s, roles in ((self.no_odom, ('sim', 'agent')),
                                   (self.no_est, ('estimator', 'agent')),
                                   (self.no_cmd, ('sim', 'controller', 'agent')))
                if spec.role in roles]

    def node_back(self, spec):
        """
        Take a respawned agent's node back into the progress line.

        :param spec: the respawned process's NodeSpec.
        """
        if spec.role == 'leader':
            self.no_leader = False
        for left_out in self._streams_of(spec):
            left_out.discard(spec.agent - 1)

    def complete(self, end_ns):
        """
        Return whether the last sample up to ``end_ns`` of every stream the bag joins arrived.

        The leader's sample and every agent's odometry, estimate and command (a stream whose
        node died is left out): the bag's reader keeps only the stamps that have all of them,
        so the drain after the clock's exit waits for each (the last command of a stamp does
        not imply the recorder already has that stamp's leader sample and estimates).
        """
        period = int(round(self.progress_period_s * 1e9)) if self.snapshots else 1
        last = end_ns - end_ns % period

        def newest(store):
            return max(store) if store else None

        streams = [(self.odom_ns, self.no_odom), (self.cmd_ns, self.no_cmd),
                   ([newest(e) for e in self.est_raw], self.no_est)]
        leader = self.no_leader or (newest(self.leader_raw) or -1) >= last
        return leader and all(t is not None and t >= last for stamps, gone in streams
                              for i, t in enumerate(stamps) if i not in gone)

    def errors(self):
        """
        Return (stamp ns, worst estimation error, worst formation error).

        At the newest stamp for which the leader's sample and every agent's odometry and
        estimate are all at hand (agents whose node died left out, :meth:`node_gone`);
        (None, None, None) while there is none.
        """
        agents = [i for i in range(self.n) if i not in self.no_odom | self.no_est]
        common = set(self.leader_raw)
        for i in agents:
            common &= set(self.odom_raw[i]) & set(self.est_raw[i])
        if not common or not agents:
            return None, None, None
        t = max(common)
        p0 = reference_from_msg(deserialize_message(self.leader_raw[t], JointTrajectory))[1].p
        est_err = form_err = 0.0
        for i in agents:
            est = reference_from_msg(deserialize_message(self.est_raw[i][t], JointTrajectory))
            odom = odometry_to_state(deserialize_message(self.odom_raw[i][t], Odometry))
            if est is None or odom is None:
                return t, None, None
            est_err = max(est_err, float(np.linalg.norm(est[1].p - p0)))
            form_err = max(form_err, float(np.linalg.norm(odom[1].p - p0 - self.offsets[i])))
        return t, est_err, form_err

    def progress(self, t_s, rtf):
        """Sim time, real-time factor, worst errors (n/a: nothing to compare) and graph."""
        t, e_est, e_form = self.errors()
        if e_est is None:
            errs = 'worst estimate error n/a  worst formation error n/a'
        else:
            errs = ('at t=%.2f s: worst estimate error %.3f m  worst formation error %.3f m'
                    % (t * 1e-9, e_est, e_form))
        out = self.no_odom | self.no_est
        if out:
            errs += '  (agent %s left out)' % ', '.join(str(i + 1) for i in sorted(out))
        return '  sim t=%6.2f s  rtf %s  %s  graph %s' % (t_s, format_rtf(rtf), errs, self.graph)

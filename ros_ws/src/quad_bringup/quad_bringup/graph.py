"""
Declarative node-graph descriptions of the scenarios (pure: no rclpy).

A :class:`GraphSpec` lists every node process of a scenario in start order, each a
:class:`NodeSpec` (name, package, executable, namespace, parameter files and overrides, remaps,
host), plus the topics the recorder keeps and the clock's lock-step settings. One description
per scenario, built from the scenario's YAML:

* :func:`single_vehicle_graph`: Chapter 2 (``chapter2``) and Chapter 3 (``chapter3``): the
  clock, one simulator and one controller in ``/quad1``, optionally a recorder;
* :func:`formation_graph`: Chapter 4 from a formation file: the clock, the topology manager,
  the leader, per agent a simulator, a controller (formation mode) and an estimator, and the
  recorder.

:meth:`GraphSpec.command_lines` gives the exact ``ros2 run`` command line of every node
(``scripts/fly.sh --print-graph``), so any node can be started by hand with the same
arguments. :class:`quad_bringup.harness.Harness` runs a description. ``host`` is ``local`` for
every node today; a host plan assigns others.
"""

import os
import shlex
from dataclasses import dataclass, field

from quad_core import names
from quad_control.factory import node_table
from quad_core.config import ConfigError, check_values, node_params
from quad_topology.formation_config import follower_controller_params, with_vehicle
from quad_sim.mujoco_engine import PHYSICS
from quad_topology.graphs import out_neighbours

from .hosts import PLAN_LOCKSTEP_WAIT_S, PLAN_RECEIVER_WAIT_S, PLAN_SUBSCRIBE_AHEAD_S
from .procs import node_command, ros_args
from .scenario import formation_config, Scenario, share_file

CONTROLLER_TABLE = node_table()

#: the order in which the harness stops a graph, by role (written once): the clock first so
#: nothing advances, the recorder last so it keeps every message sent before.
STOP_ORDER = ('clock', 'controller', 'estimator', 'agent', 'leader', 'topology', 'sim', 'other',
              'recorder')

#: process layouts of the formation: one process per node (the design), or one process per
#: agent hosting its simulator, controller and estimator (:mod:`quad_bringup.group`)
LAYOUTS = ('per-node', 'per-agent')

#: ticks the formation's clock may run ahead of the slowest acknowledgement
#: (``lockstep_window_n``); measured in the README's performance section
LOCKSTEP_WINDOW_N = 10

#: control periods per ``/clock`` tick of a lock-step formation graph: the clock publishes
#: every 5th period (20 Hz of sim time at 100 Hz) and every node stepped by it (simulator,
#: estimator, leader) flies each period up to the tick as its inputs arrive, as it does for
#: ticks that come late, so every sample is the same (the graph still equals the offline run)
#: while ``/clock`` (19 of the 5-agent graph's 66 deliveries per period) costs a fifth.
#: Measured (2026-12-23, ``fly.sh --rtf 0 --duration 15``, alternating, 5 agents per-node):
#: real-time factor 1.25, 1.20, 1.23, 1.23 against 0.89, 1.16, 0.95, 0.72 with every period
#: (with the window of 10 ticks; with the window below, 2 ticks of 5 periods: 1.13 and 1.00
#: against 0.92 and 0.91).
#: A free-running graph keeps a tick per period (its simulators step on the ticks).
CLOCK_PERIODS_PER_TICK = 5


def clock_periods_per_tick(lockstep, periods=None):
    """
    Return the control periods per ``/clock`` tick of a formation graph.

    :param lockstep: lock-step stepping (free-running: 1).
    :param periods: the wanted value, or None for :data:`CLOCK_PERIODS_PER_TICK`.
    :returns: int.
    :raises ConfigError: for a value that is not an integer >= 1.
    """
    if not lockstep:
        return 1
    k = CLOCK_PERIODS_PER_TICK if periods is None else periods
    if isinstance(k, bool) or not isinstance(k, int) or k < 1:
        raise ConfigError('clock_periods_per_tick must be an integer >= 1 (got %r)' % (k,))
    return k


#: free-running estimators subscribe to the next graph's in-neighbours this long before the
#: switch (sim s), so that their samples are there at the switch
FREE_RUNNING_SUBSCRIBE_AHEAD_S = 0.2
#: lock-step estimators of any graph subscribe to the next graph's in-neighbours this long
#: before the switch (sim s; the value of a host plan): with subscriptions made at the switch a
#: 5-agent graph on a loaded 2-core machine once had a new receiver paired only after more
#: than the senders' 1 s hold, the receiver left the neighbour out and the graph no longer
#: equalled the offline run; made ahead, the pairing has the last 0.9 s of the period before
LOCKSTEP_SUBSCRIBE_AHEAD_S = PLAN_SUBSCRIBE_AHEAD_S

#: executables that subscribe to /clock themselves (they step on its ticks)
CLOCK_STEPPED = ('sim_node', 'estimator_node', 'leader_node')
#: node names that differ from their executable's name
NODE_NAMES = {'bench_agent_relay': 'relay_node'}


@dataclass
class NodeSpec:
    """
    One node process of a graph.

    :param name: unique name of the process in the graph (e.g. ``sim1``); logs are
        ``<name>.log``.
    :param package: ROS package.
    :param executable: executable in the package.
    :param role: ``clock``, ``sim``, ``controller``, ``estimator``, ``agent`` (a group),
        ``leader``, ``topology``, ``recorder`` or ``other`` (sets the stop order,
        :data:`STOP_ORDER`).
    :param namespace: node namespace (e.g. ``/quad1``), or ''.
    :param params_files: parameter files, applied in order.
    :param params: parameter overrides (given after the files, as ``-p``).
    :param remaps: topic remappings ``{from: to}``.
    :param use_sim_time: set ``use_sim_time``.
    :param agent: agent number (1-based) or None.
    :param host: the host the node runs on.
    :param members: for a process hosting several nodes (``node_group``), their NodeSpecs;
        the group's own namespace, files and parameters are then unused.
    """

    name: str
    package: str
    executable: str
    role: str = 'other'
    namespace: str = ''
    params_files: list = field(default_factory=list)
    params: dict = field(default_factory=dict)
    remaps: dict = field(default_factory=dict)
    use_sim_time: bool = True
    agent: int = None
    host: str = 'local'
    members: list = field(default_factory=list)

    def ros_args(self):
        """
        Return the arguments after ``--ros-args``.

        :returns: list of str.
        """
        return ros_args(namespace=self.namespace or None, params_files=self.params_files,
                        params=self.params, use_sim_time=self.use_sim_time,
                        remaps=self.remaps)

    def argv(self, use_ros2=None):
        """
        Return the command that starts the node (``ros2 run`` when present).

        :param use_ros2: force (True) or avoid (False) ``ros2 run``.
        :returns: list of str.
        """
        if self.members:
            args = []
            for m in self.members:
                args += ['--node', m.executable, '--ros-args'] + m.ros_args()
            return node_command(self.package, self.executable, use_ros2=use_ros2) + args
        return node_command(self.package, self.executable, self.ros_args(), use_ros2=use_ros2)

    def ros_names(self):
        """
        Return the full ROS names of the nodes this process hosts (``/quad1/sim_node``).

        :returns: list of str.
        """
        if self.members:
            return [n for m in self.members for n in m.ros_names()]
        name = self.remaps.get('__node') or NODE_NAMES.get(self.executable, self.executable)
        return [self.namespace.rstrip('/') + '/' + name]

    def command_line(self):
        """
        Return the ``ros2 run`` command line of the node, quoted for a shell.

        :returns: str.
        """
        return shlex.join(self.argv(use_ros2=True))


@dataclass
class GraphSpec:
    """
    A scenario's node graph.

    :param scenario: scenario name.
    :param nodes: node processes in start order (the clock last).
    :param duration_s: sim seconds the clock runs.
    :param rtf: real-time factor of the clock (0: as fast as possible).
    :param lockstep: lock-step stepping.
    :param record_topics: topics the recorder keeps ([] without a recorder).
    :param namespaces: vehicle namespaces, agent 1 first.
    :param config: the scenario's configuration (parameter files, or the formation file).
    """

    scenario: str
    nodes: list
    duration_s: float
    rtf: float
    lockstep: bool
    record_topics: list
    namespaces: list
    config: dict = field(default_factory=dict)

    def node(self, name):
        """
        Return the node called ``name``.

        :param name: process name.
        :returns: NodeSpec.
        :raises KeyError: when absent.
        """
        for n in self.nodes:
            if n.name == name:
                return n
        raise KeyError(name)

    @property
    def names(self):
        """Process names in start order."""
        return [n.name for n in self.nodes]

    def stop_groups(self, at_once=False):
        """
        Return the process names grouped by role, in the order the harness stops them.

        :param at_once: one group instead, the clock first in line (after a Ctrl-C the user
            is waiting: nothing advances once the clock has stopped, the recorder writes what
            it holds as it stops; 19 processes tearing down on 2 cores took 2.1-2.5 s when
            each role waited for the one before).
        :returns: list of lists of str (:data:`STOP_ORDER`).
        """
        groups = [[n.name for n in self.nodes if n.role == r] for r in STOP_ORDER]
        known = set(STOP_ORDER)
        groups.insert(-1, [n.name for n in self.nodes if n.role not in known])
        if at_once:
            return [sorted((n for g in groups for n in g), key=lambda n: n != 'clock')]
        return [g for g in groups if g]

    def command_lines(self):
        """
        Return one ``ros2 run`` command line per node, in start order.

        :returns: list of str.
        """
        return ['# %s (host %s)\n%s' % (n.name, n.host, n.command_line()) for n in self.nodes]


#: a topic each role publishes (a process is in the graph while its topics have publishers)
ROLE_TOPICS = {'sim': (names.ODOM,), 'controller': (names.CMD_WRENCH,),
               'estimator': (names.ESTIMATE,),
               'agent': (names.ODOM, names.CMD_WRENCH, names.ESTIMATE),
               'leader': (names.LEADER_STATE,), 'topology': (names.TOPOLOGY_GRAPHS,),
               'recorder': (names.RECORDER_ACK,), 'clock': (names.CLOCK,)}


def published_topics(spec):
    """
    Return topics that process ``spec`` publishes (what tells another host it is there).

    :param spec: NodeSpec.
    :returns: list of str.
    """
    return [names.agent_topic(spec.agent, t) if spec.agent else t
            for t in ROLE_TOPICS.get(spec.role, ())]


def clock_subscriptions(nodes):
    """
    Return how many /clock subscriptions the nodes make (the clock waits for them to match).

    rclpy's time source subscribes once in every node with ``use_sim_time``; a node stepped by
    /clock (:data:`CLOCK_STEPPED`, and the markers node) takes that subscription's place with its
    own (:func:`quad_core.node_utils.subscribe_clock`).

    :param nodes: NodeSpecs (groups count their members).
    :returns: int.
    """
    n = 0
    for spec in nodes:
        for m in spec.members or [spec]:
            n += int(m.use_sim_time or m.executable in CLOCK_STEPPED)
    return n


#: whose subscriptions each executable's first data sample waits for (the start protocol of
#: the volatile data topics, ``first_sample_readers``): the executables of the same agent
#: (None: any agent) that read its topic in lock-step, then the recorder, or the clock when no
#: recorder acknowledges the odometry on its behalf
FIRST_SAMPLE_READERS = {
    'sim_node': ('controller_node', 'recorder|sim_clock'),
    'controller_node': ('sim_node', 'recorder'),
    'estimator_node': ('controller_node', 'recorder'),
    'leader_node': ('recorder',),
    'recorder': ('sim_clock',),
}


def hold_first_samples(nodes, first_graph=None):
    """
    Set ``first_sample_readers`` of every node from :data:`FIRST_SAMPLE_READERS`.

    Lock-step graphs only: free-running, the clock does not wait for a held sample, so
    holding one would only start that node late.

    A reader that is not in the graph is left out (``a|b``: a if it is in the graph, else b).
    With the formation's first digraph, an estimator's and the leader's first samples also
    wait for the estimators that take them in it.

    :param nodes: NodeSpecs (groups: their members); changed in place.
    :param first_graph: adjacency (n, n + 1) of the first digraph, or None.
    """
    members = [m for spec in nodes for m in (spec.members or [spec])]
    where = {(m.executable, m.agent if m.namespace else None): m.ros_names()[0]
             for m in members}
    for m in members:
        readers = []
        for choice in FIRST_SAMPLE_READERS.get(m.executable, ()):
            for exe in choice.split('|'):
                name = where.get((exe, m.agent)) or where.get((exe, None))
                if name:
                    readers.append(name)
                    break
        sender = {'estimator_node': m.agent, 'leader_node': 0}.get(m.executable)
        if first_graph is not None and sender is not None:
            readers += [where[k] for k in (('estimator_node', j)
                                           for j in out_neighbours(first_graph, sender))
                        if k in where]
        if readers:
            m.params['first_sample_readers'] = readers


#: the longest wall wait of a small graph's start (the clock's for its readers and the topics it
#: waits for, the harness's for its observer's subscriptions) ...
START_TIMEOUT_S = 60.0
#: ... and per process of a larger one: the processes import and discover together on the
#: machine's cores (2 here), so a graph's start grows with its size (32 agents one process per
#: node, 101 processes: the clock's node came up about 75 s after it was launched, and a fixed
#: 60 s wait then started the ticks before estimator 4's /clock subscription had matched)
START_TIMEOUT_S_PER_PROCESS = 2.0


def start_timeout_s(processes):
    """
    Return the longest wall wait of the start of a graph of ``processes`` processes.

    :param processes: the graph's processes, the harness included.
    :returns: float (s).
    """
    return max(START_TIMEOUT_S, START_TIMEOUT_S_PER_PROCESS * processes)


def _whole_periods(rate_hz, k):
    """
    Return ``k``, or 1 when a tick of ``k`` periods would not fall on a period's instant.

    The clock's tick is ``round(1e9 k / rate)`` ns; the nodes' period ``round(1e9 / rate)``:
    at 100 Hz a tick of 5 periods is 50 ms exactly, at 30 Hz it would not be 5 periods, and
    a node would fly to an instant between two periods. Also 1 where the tick rate would fall
    below the clock's 1 Hz.
    """
    period_ns = int(round(1e9 / rate_hz))
    if int(round(1e9 * k / rate_hz)) != k * period_ns or rate_hz / k < 1.0:
        return 1
    return k


def _clock(odom_topics, duration_s, rtf, lockstep, wait, record, nodes, files=(), rate_hz=None,
           window_n=1, harness_ack=False):
    acks = ([names.RECORDER_ACK] if record else []) + ([names.HARNESS_ACK] if harness_ack
                                                       else [])
    params = {'duration_s': float(duration_s), 'real_time_factor': float(rtf),
              'lockstep': bool(lockstep), 'odom_topics': list(odom_topics),
              'wait_for_topics': list(wait),
              'ack_topics': acks or [''],
              'odom_acked_by': names.RECORDER_ACK if record else '',
              'lockstep_window_n': int(window_n),
              'clock_subscriptions_n': clock_subscriptions(nodes),
              # (the nodes, the clock and the harness)
              'start_timeout_s': start_timeout_s(len(nodes) + 2)}
    if rate_hz is not None:
        params = dict({'rate_hz': float(rate_hz)}, **params)
    return NodeSpec('clock', 'quad_sim', 'sim_clock', role='clock', params_files=list(files),
                    params=params, use_sim_time=False)


def _recorder(topics, bag_dir, ack_topics, snapshot_topics=(), tf=False, bag_limits=None):
    params = {'topics': list(topics), 'output_dir': bag_dir, 'ack_topics': list(ack_topics),
              'tf_from_odometry': bool(tf)}
    params.update({k: float(v) for k, v in (bag_limits or {}).items()})
    if snapshot_topics:
        params['snapshot_topics'] = list(snapshot_topics)
    return NodeSpec('recorder', 'quad_recorder', 'recorder', role='recorder', params=params)


def formation_snapshot_topics(n):
    """
    Return the topics the recorder republishes once per second for the progress monitor.

    :param n: number of agents.
    :returns: list of str (the leader's state, every odometry, estimate and command: the
        command of a stamp is the last message of its period, so the harness's drain waits
        for it).
    """
    return [names.LEADER_STATE] + [names.agent_topic(i, t) for i in range(1, n + 1)
                                   for t in (names.ODOM, names.ESTIMATE, names.CMD_WRENCH)]


def single_vehicle_topics(namespace, adaptive):
    """
    Return the topics a recorder keeps for one vehicle.

    :param namespace: e.g. ``/quad1``.
    :param adaptive: also the adaptive diagnostics.
    :returns: list of str.
    """
    rel = [names.ODOM, names.CMD_WRENCH] + ([names.ADAPTIVE_DIAGNOSTICS] if adaptive else []) \
        + [names.ATTITUDE_ERROR]
    return ['%s/%s' % (namespace, r) for r in rel] + [names.DIAGNOSTICS]


def single_vehicle_graph(scenario='chapter2', duration_s=60.0, rtf=1.0, lockstep=True,
                         bag_dir=None, observed=True):
    """
    Describe the single-vehicle graph of Chapter 2 or 3.

    :param scenario: a :class:`quad_bringup.scenario.Scenario` (files and overrides), or
        ``chapter2`` or ``chapter3`` (a parameter file in quad_bringup/config).
    :param duration_s: sim seconds.
    :param rtf: real-time factor (0: as fast as possible).
    :param lockstep: lock-step stepping.
    :param bag_dir: start a recorder writing this bag (None: no recorder).
    :param observed: the clock also waits for the harness observer (:data:`HARNESS_READY`)
        and, in lock-step, for its acknowledgement of each state (:data:`HARNESS_ACK`,
        :class:`quad_bringup.observers.VehicleObserver` with ``ack=True``).
    :returns: GraphSpec (its ``config``: ``scenario``, ``files``).
    """
    scenario = Scenario.of(scenario)
    files = list(scenario.files)
    ns = names.namespace(1)
    odom, cmd = names.agent_topic(1, names.ODOM), names.agent_topic(1, names.CMD_WRENCH)
    ctrl = dict({'body_frame_id': names.body_frame(1)}, **scenario.controller)
    adaptive = ctrl.get('controller', node_params(files, 'controller_node').get(
        'controller', 'lqr')) != 'lqr'
    nodes = [
        NodeSpec('sim', 'quad_sim', 'sim_node', role='sim', namespace=ns, agent=1,
                 params_files=files, params=dict({'quad_id': 1, 'lockstep': bool(lockstep)},
                                                 **scenario.sim)),
        NodeSpec('controller', 'quad_control', 'controller_node', role='controller',
                 namespace=ns, agent=1, params_files=files, params=ctrl),
    ]
    wait = [odom, cmd]
    topics = single_vehicle_topics(ns, adaptive) if bag_dir else []
    if bag_dir:
        nodes.append(_recorder(topics, bag_dir, [odom]))
        wait.append(names.RECORDER_READY)
    if observed:
        wait.append(names.HARNESS_READY)
    nodes.append(_clock([odom], duration_s, rtf, lockstep, wait, bool(bag_dir), nodes, files,
                        harness_ack=observed and lockstep))
    if lockstep:
        hold_first_samples(nodes)
    return GraphSpec(scenario.name, nodes, float(duration_s), float(rtf), bool(lockstep),
                     topics, [ns], {'scenario': scenario, 'files': files})


def _floats(v):
    if isinstance(v, (list, tuple)) or hasattr(v, 'tolist'):
        return [float(x) for x in v]
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v


def estimator_params(cfg, i, lockstep=True):
    """
    Return the parameters of agent ``i``'s estimator node from a formation file.

    :param cfg: loaded formation file (:func:`quad_bringup.scenario.formation_config`).
    :param i: agent number (1-based).
    :param lockstep: lock-step stepping.
    :returns: dict of estimator_node parameters.
    """
    e = {k: float(x) for k, x in cfg.gains.items()}
    e.update({'agent_id': i, 'initial_position_m': _floats(cfg.est_p0[i - 1]),
              'initial_yaw_rad': float(cfg.est_psi0[i - 1]),
              'rate_hz': cfg.estimator_rate_hz, 'substeps_n': int(cfg.substeps),
              'lockstep': bool(lockstep), 'information': cfg.information})
    if cfg.neighbour_rate_tau_s is not None:
        e['neighbour_rate_tau_s'] = float(cfg.neighbour_rate_tau_s)
    if cfg.links.active:
        e['link_seed'] = cfg.links.seed
        e['link_delay_periods'], e['link_dropout'] = cfg.links.row(i)
    e['subscribe_ahead_s'] = (LOCKSTEP_SUBSCRIBE_AHEAD_S if lockstep
                              else FREE_RUNNING_SUBSCRIBE_AHEAD_S)
    return e


#: a graph of more processes than this (with the harness's) is large: 7 agents one process per
#: node and more, 8 agents one process per agent and more
LARGE_GRAPH_PROCESSES = 28

#: the estimator parameters of a lock-step graph of more processes than
#: :data:`LARGE_GRAPH_PROCESSES` (16 agents one process per node: 53
#: processes), those of a host plan (:mod:`quad_bringup.hosts`): on a 2-core machine a
#: sender's new receiver at a graph switch was paired after up to 0.94 s (close to the 1 s
#: hold, some not in time: the receiver left the neighbour out and the graph no longer
#: equalled the offline run, 0.58 m apart after 2 s), and a simulator was silent for 2 s at a
#: switch (the discovery of 48 new subscriptions at once); so subscriptions are made 0.9 s of
#: sim time ahead of a switch, a sender holds a sample up to 5 s for a new receiver and every
#: lock-step wait is 6 s
LARGE_GRAPH_ESTIMATOR_PARAMS = {'receiver_wait_s': PLAN_RECEIVER_WAIT_S,
                                'subscribe_ahead_s': PLAN_SUBSCRIBE_AHEAD_S,
                                'lockstep_wait_s': PLAN_LOCKSTEP_WAIT_S}


def _agent_nodes(cfg, i, lockstep, waits, extra_estimator_params):
    """
    Describe agent ``i``'s simulator, controller and estimator in a formation graph.

    :param cfg: :class:`quad_topology.formation_config.Formation`.
    :param i: agent (1-based).
    :param lockstep: lock-step stepping.
    :param waits: the simulator's lock-step waits (``lockstep_wait_s``), or {}.
    :param extra_estimator_params: extra parameters of the estimator, or None.
    :returns: (sim NodeSpec, controller NodeSpec, estimator NodeSpec).
    """
    ns, v, rate = names.namespace(i), cfg.vehicle, cfg.estimator_rate_hz
    sim = NodeSpec('sim%d' % i, 'quad_sim', 'sim_node', role='sim', namespace=ns, agent=i,
                   params_files=[share_file('quad_sim', 'config', 'sim.yaml')], params={
                       'quad_id': i, 'mass_kg': float(v['mass_kg']),
                       'inertia_kgm2': _floats(v['inertia_kgm2']),
                       'max_thrust_n': float(v['max_thrust_n']),
                       'max_torque_nm': float(v['max_torque_nm']),
                       'initial_position_m': _floats(cfg.p0[i - 1]),
                       'initial_yaw_rad': float(cfg.psi0[i - 1]),
                       'publish_rate_hz': rate, 'lockstep': bool(lockstep), **waits,
                       **{k: v[k] for k in ('physics', 'vehicle', 'ground', 'ground_z_m')
                          if k in v}})
    c = check_values(CONTROLLER_TABLE, follower_controller_params(cfg),
                     '%s [controller]' % cfg.path)
    c.update({'reference_source': 'topic', 'control_rate_hz': rate,
              'formation_offset_m': _floats(cfg.offsets[i - 1]),
              'body_frame_id': names.body_frame(i), 'wait_for_reference': bool(lockstep)})
    ctrl = NodeSpec('controller%d' % i, 'quad_control', 'controller_node', role='controller',
                    namespace=ns, agent=i,
                    params_files=[share_file('quad_control', 'config', 'lqr.yaml')], params=c,
                    remaps={names.REFERENCE: names.ESTIMATE})
    e = dict(estimator_params(cfg, i, lockstep), **(extra_estimator_params or {}))
    est = NodeSpec('estimator%d' % i, 'quad_estimator', 'estimator_node', role='estimator',
                   namespace=ns, agent=i, params=e)
    return sim, ctrl, est


def _view_nodes(cfg, markers, view_port):
    """
    Describe the markers node and the live view of a formation graph, as asked.

    :param cfg: :class:`quad_topology.formation_config.Formation`.
    :param markers: add the markers node.
    :param view_port: the live view's port, or None.
    :returns: (list of NodeSpec, the topics recorded and shown).
    """
    nodes = []
    shown = names.formation_topics(cfg.n) + (
        [names.MARKERS, names.FORMATION_ERRORS] if markers else [])
    if markers:
        nodes.append(NodeSpec('markers', 'quad_topology', 'markers_node', role='other',
                              params={'config_file': cfg.path}))
    if view_port is not None:
        nodes.append(NodeSpec('live_view', 'quad_bringup', 'live_view', role='other',
                              params={'port': int(view_port), 'topics': shown}))
    return nodes, shown


def _leader_node(cfg, lockstep, extra_estimator_params):
    """
    Describe the virtual leader of a formation graph.

    :param cfg: :class:`quad_topology.formation_config.Formation`.
    :param lockstep: lock-step stepping.
    :param extra_estimator_params: the estimators' extra parameters (their
        ``receiver_wait_s`` is also the leader's), or None.
    :returns: NodeSpec.
    """
    params = dict({'trajectory': cfg.leader_trajectory, 'rate_hz': cfg.estimator_rate_hz,
                   'information': cfg.information, 'publish_ahead_n': 0 if lockstep else 1,
                   'lockstep': bool(lockstep)}, **cfg.bounds)
    params.update({k: v for k, v in (extra_estimator_params or {}).items()
                   if k == 'receiver_wait_s'})
    return NodeSpec('leader', 'quad_topology', 'leader_node', role='leader', params=params)


def formation_graph(cfg_path=None, duration_s=20.0, rtf=1.0, lockstep=True, bag_dir=None,
                    observed=True, extra_estimator_params=None, layout='per-node',
                    window_n=LOCKSTEP_WINDOW_N, markers=False, view_port=None,
                    bag_limits=None, physics=None, vehicle=None, periods_per_tick=None):
    """
    Describe the Chapter 4 formation graph from a formation file.

    :param cfg_path: formation YAML (default: the installed one).
    :param duration_s: sim seconds.
    :param rtf: real-time factor (0: as fast as possible).
    :param lockstep: lock-step stepping.
    :param bag_dir: start a recorder writing this bag (None: no recorder).
    :param observed: the clock also waits for the harness observer.
    :param extra_estimator_params: extra parameters for every estimator (its
        ``receiver_wait_s`` also the leader's, its ``lockstep_wait_s`` also the simulators'
        and the clock's); default: :data:`LARGE_GRAPH_ESTIMATOR_PARAMS` for a lock-step graph
        of more than :data:`LARGE_GRAPH_PROCESSES` processes, else
        none.
    :param layout: one of :data:`LAYOUTS`.
    :param window_n: the periods the clock may run ahead (its ``lockstep_window_n`` with a
        tick per period; with several, the ticks of as many periods or fewer).
    :param markers: add the markers node (``/formation/markers`` for RViz and Foxglove); the
        recorder keeps its arrays.
    :param view_port: add the live view (:mod:`quad_bringup.live_view`, a Foxglove WebSocket
        server on this port serving every recorded topic; implies ``markers``), or None.
    :param bag_limits: the recorder's file limits, ``max_bag_duration_s`` and
        ``max_bag_size_mb`` (default: one MCAP file).
    :param physics: every simulator's engine (``native`` or ``mujoco``,
        :data:`quad_sim.mujoco_engine.PHYSICS`), over the file's ``vehicle.physics``; None:
        the file's (default native).
    :param vehicle: every vehicle's file by name (:mod:`quad_core.vehicles`), over the
        file's ``vehicle``; None: the file's.
    :param periods_per_tick: control periods per ``/clock`` tick in lock-step (None:
        :data:`CLOCK_PERIODS_PER_TICK`; the benchmark's frozen relays fly 1).
    :returns: GraphSpec (``config['cfg']`` is the loaded formation file, ``physics`` and
        ``vehicle`` applied: the offline twin flies the same engine and vehicle).
    :raises quad_core.config.ConfigError: for a malformed formation file or layout.
    """
    args = (cfg_path, duration_s, rtf, lockstep, bag_dir, observed)
    rest = (layout, window_n, markers, view_port, bag_limits, physics, vehicle,
            clock_periods_per_tick(lockstep, periods_per_tick))
    graph = _formation_graph(*args, extra_estimator_params, *rest)
    if lockstep and extra_estimator_params is None and \
            len(graph.nodes) + 1 > LARGE_GRAPH_PROCESSES:
        # (a large graph: the waits of a host plan, LARGE_GRAPH_ESTIMATOR_PARAMS)
        graph = _formation_graph(*args, dict(LARGE_GRAPH_ESTIMATOR_PARAMS), *rest)
    return graph


def _formation_graph(cfg_path, duration_s, rtf, lockstep, bag_dir, observed,
                     extra_estimator_params, layout, window_n, markers, view_port, bag_limits,
                     physics, vehicle, periods_per_tick):
    """Describe the formation graph (:func:`formation_graph`, its waits decided)."""
    if layout not in LAYOUTS:
        raise ConfigError('layout must be one of %s (got %r)' % (LAYOUTS, layout))
    cfg_path = os.path.abspath(cfg_path or share_file('quad_topology', 'config',
                                                      'formation.yaml'))
    cfg = formation_config(cfg_path)
    if vehicle is not None:
        cfg = with_vehicle(cfg, vehicle)
    if physics is not None:
        cfg = cfg.replace(vehicle=dict(cfg.vehicle, physics=physics))
    if cfg.vehicle.get('physics', 'native') not in PHYSICS:
        raise ConfigError('%s: vehicle.physics must be one of %s (got %r)'
                          % (cfg_path, ', '.join(PHYSICS), cfg.vehicle['physics']))
    if cfg.vehicle.get('physics') == 'mujoco':
        # (a world: the ground plane the report's ground_z_m names, in the twin as well)
        from quad_analysis.formation_report import planned_ground_level
        cfg = cfg.replace(vehicle=dict(cfg.vehicle, ground=True,
                                       ground_z_m=planned_ground_level(cfg, duration_s)))
    n, rate = cfg.n, cfg.estimator_rate_hz
    wait = [names.LEADER_STATE, names.TOPOLOGY_GRAPHS] + [
        names.agent_topic(i, t) for i in range(1, n + 1)
        for t in (names.ODOM, names.CMD_WRENCH, names.ESTIMATE)]
    waits = {k: float(v) for k, v in (extra_estimator_params or {}).items()
             if k == 'lockstep_wait_s'}
    sims, ctrls, ests = zip(*[_agent_nodes(cfg, i, lockstep, waits, extra_estimator_params)
                              for i in range(1, n + 1)])
    if layout == 'per-agent':
        nodes = [NodeSpec('agent%d' % (k + 1), 'quad_bringup', 'node_group', role='agent',
                          namespace=sim.namespace, agent=k + 1, members=[sim, ctrl, est])
                 for k, (sim, ctrl, est) in enumerate(zip(sims, ctrls, ests))]
    else:
        nodes = list(sims + ctrls + ests)
    nodes.append(NodeSpec('topology', 'quad_topology', 'topology_node', role='topology',
                          params={'config_file': cfg_path}))
    nodes.append(_leader_node(cfg, lockstep, extra_estimator_params))
    views, shown = _view_nodes(cfg, markers or view_port is not None, view_port)
    nodes += views
    odoms = [names.agent_topic(i, names.ODOM) for i in range(1, n + 1)]
    topics = shown if bag_dir else []
    if bag_dir:
        nodes.append(_recorder(topics, bag_dir, odoms, formation_snapshot_topics(n), tf=True,
                               bag_limits=bag_limits))
        wait.append(names.RECORDER_READY)
    if observed:
        wait.append(names.HARNESS_READY)
    k = _whole_periods(rate, periods_per_tick)
    # (the window in ticks of k periods: the clock runs at most as far ahead in sim time as
    # with a tick per period; 500 ms ahead, with 10 ticks of 5, put a late joiner's first
    # odometry and an interrupted flight's end that far behind the clock)
    nodes.append(_clock(odoms, duration_s, rtf, lockstep, wait, bool(bag_dir), nodes,
                        rate_hz=rate / k, window_n=1 + (int(window_n) - 1) // k))
    nodes[-1].params.update(waits)
    if lockstep:
        hold_first_samples(nodes, cfg.graphs[0])
    return GraphSpec('formation', nodes, float(duration_s), float(rtf), bool(lockstep), topics,
                     [names.namespace(i) for i in range(1, n + 1)],
                     {'cfg': cfg, 'path': cfg_path, 'layout': layout})

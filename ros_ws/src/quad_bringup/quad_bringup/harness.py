"""
The one harness that runs a node-graph description (:mod:`quad_bringup.graph`).

Every flight, the benchmark and every integration test run their graph through
:class:`Harness`::

    graph = formation_graph(duration_s=20.0, bag_dir='runs/x/bag')
    with Harness(graph, 'runs/x', observer=FormationObserver(...)) as h:
        result = h.run()

What it does, in this order:

1. its own rclpy context in the graph's ROS domain, discovery kept to the machine
   (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` unless the caller's environment says
   otherwise); a domain in which a graph already runs is refused (:class:`DomainInUse`,
   ``domain_id='auto'`` picks a free one);
2. run folder and ``logs/`` (one log per process, ``<name>.log``), and an observer node
   (:class:`Observer`);
3. start order: the description's (the clock last);
4. readiness: once the observer's subscriptions have matched their publishers it publishes
   :data:`quad_core.names.HARNESS_READY` (latched), which the clock waits for, so no sample
   is lost to slow discovery;
5. :meth:`Harness.run` spins until the clock exits (its duration reached), watches every
   process at 20 Hz (the fault policy below), prints the observer's progress line, then
   drains the last samples;
6. ordered stop (:data:`quad_bringup.graph.STOP_ORDER`: clock first, recorder last; SIGINT,
   then SIGTERM, then SIGKILL), observer node destroyed, context shut down.

Fault policy: a node process that exits before the end (crash, SIGKILL) does not end the run.
The harness records a fault (:attr:`Harness.faults`: sim time, process, what happened), and
announces the full names of its nodes on :data:`quad_core.names.GRAPH_GONE` (latched), so
every lock-step wait for them ends at once (:mod:`quad_core.liveness`); the rest flies on to
the duration. A process found stopped (SIGSTOP) and continued again is recorded too (its
peers treat it as silent after one ``lockstep_wait_s``). The clock is the exception: without
it nothing can go on, so its death (a signal, an error status, or an exit before the
duration) is recorded and the run ends, every process is stopped and the report made of what
was flown. ``strict=True`` raises :class:`quad_core.errors.ProcessDied` instead, for tools
that must not go on.
``respawn=True`` starts a dead process again with the same command line (every role but the
clock and the recorder, whose bag folder exists): recorded as ``respawned``, and once its
nodes publish again (a publisher endpoint that was not there at the death) as ``back``, when
they leave ``/graph/gone`` and are waited for again.

This is the place where a host plan or a live viewer plugs in: processes are
started in :meth:`Harness.start`, watched in :meth:`Harness.check`, signalled through
:meth:`Harness.signal` (which records the signal as intended) and stopped in
:meth:`Harness.stop`.
"""

import collections
import faulthandler
import os
import shutil
import signal
import threading
import time
from dataclasses import dataclass

import rclpy
from rclpy.duration import Duration
from rosgraph_msgs.msg import Clock as ClockMsg
from diagnostic_msgs.msg import DiagnosticArray
from std_msgs.msg import Empty, String

from quad_core import names
from quad_core.config import ConfigError
from quad_core.errors import DomainInUse, StartTimeout
from quad_core.liveness import encode_gone, full_name
from quad_core.msgs import ns_to_stamp, stamp_to_ns
from quad_core.node_utils import make_executor
from quad_core.health import ERROR
from quad_core.qos import CLOCK_QOS, LATCHED_QOS, STATUS_QOS

from .cli import format_rtf
from .domains import domain_check_s, domain_context, free_domain, graph_users
from .graph import published_topics
from .procs import Process, cpu_seconds_by_group, isolated_env, stop_all
from .supervision import Supervisor


#: waits (s) after SIGINT, SIGTERM and SIGKILL when a run is interrupted (README, "Failure
#: behaviour": every node stopped within 2 s of a Ctrl-C)
INTERRUPTED_STOP_WAITS_S = (1.3, 0.3, 0.3)

#: a host without the clock ends its share this long after the clock or the clock host's
#: harness left (wall s), should the clock's host never say that it ended
HOST_CLOCK_GONE_S = 10.0

#: longest wall time (s) the observer's own teardown (executor, node, context) may take: once
#: (1 of 16 test-suite runs, a busy core) rclpy's ``Publisher.destroy`` never returned, inside
#: Fast DDS, and the suite hung for good; past this the process writes every thread's
#: traceback to stderr and exits with status 1, which a test runner reports as a crash
TEARDOWN_HANG_S = 60.0

#: how long the clock's host waits for the other hosts to acknowledge the end (wall s)
HOST_DONE_ACK_S = 2.0

#: how often a host without the clock looks for the clock host's harness node (wall s)
HOST_LOOK_PERIOD_S = 0.5


class Observer:
    """
    A watcher inside the harness process (its subscriptions live on the harness node).

    Subclasses override :meth:`attach` (create subscriptions, return those that must match
    before the clock starts), :attr:`t_ns` (newest sim time seen), :meth:`progress` and
    :meth:`complete`.
    """

    #: sim seconds between progress lines
    progress_period_s = 1.0

    def attach(self, node):
        """
        Create the observer's subscriptions on ``node``.

        :param node: the harness's rclpy node.
        :returns: list of subscriptions that must match a publisher before readiness.
        """
        return []

    @property
    def t_ns(self):
        """Newest sim time seen (ns), or None before the first sample."""
        return None

    def progress(self, t_s, rtf):
        """
        Return the progress line at sim time ``t_s``.

        :param t_s: sim time (s).
        :param rtf: real-time factor over the last few progress lines (None on the first).
        :returns: str.
        """
        return '  sim t=%6.2f s  real-time factor %s' % (t_s, format_rtf(rtf))

    def node_gone(self, spec):
        """
        Take note that a node process died (the fault policy calls it once per death).

        :param spec: its NodeSpec.
        """

    def node_back(self, spec):
        """
        Take note that a respawned node process publishes again.

        :param spec: its NodeSpec.
        """

    def complete(self, end_ns):
        """
        Return whether every sample up to ``end_ns`` has arrived (the drain stops then).

        :param end_ns: the clock's final tick (ns).
        :returns: bool.
        """
        return True


@dataclass
class RunResult:
    """
    What :meth:`Harness.run` measured.

    :param wall_s: wall seconds from the first observed sample to the clock's exit.
    :param sim_s: sim seconds observed over that time.
    :param clock_status: the clock's exit status.
    :param harness_cpu_s: CPU seconds the harness process itself (observer, progress) used
        over that time.
    :param cpu_s: CPU seconds of each node process over that time (sampled at 2 Hz while it
        runs, so a process that exits early counts up to its last sample).
    :param faults: what the fault policy recorded, in order: dicts ``t_s`` (sim time when
        seen, None before the first tick), ``wall_s`` (since the run started), ``node``
        (process name), ``nodes`` (its ROS nodes) and ``what``.
    :param interrupted: the run was ended early by Ctrl-C or SIGTERM.
    """

    wall_s: float
    sim_s: float
    clock_status: int
    harness_cpu_s: float = 0.0
    cpu_s: dict = None
    faults: list = None
    interrupted: bool = False

    def cpu_pct(self):
        """Return name -> CPU in percent of one core over the run."""
        if not self.cpu_s or self.wall_s <= 0:
            return {}
        return {n: 100.0 * c / self.wall_s for n, c in self.cpu_s.items()}

    @property
    def harness_cpu_pct(self):
        """Return the harness's CPU in percent of one core over the run, or None."""
        return 100.0 * self.harness_cpu_s / self.wall_s if self.wall_s > 0 else None

    @property
    def real_time_factor(self):
        """Sim seconds per wall second, or None."""
        return self.sim_s / self.wall_s if self.wall_s > 0 else None


class Harness:
    """
    Runs a :class:`quad_bringup.graph.GraphSpec`; see the module docstring.

    :param graph: the description.
    :param run_dir: run folder (created; logs in ``logs/``).
    :param domain_id: ROS domain (default: the environment's ``ROS_DOMAIN_ID``, or 0).
    :param observer: an :class:`Observer`, or None for a bare one.
    :param progress: print progress lines.
    :param ready_timeout_s: longest wait for the observer's subscriptions to match.
    :param strict: raise :class:`quad_core.errors.ProcessDied` when a process other than the
        clock exits unasked, instead of the fault policy.
    :param check_domain: before starting anything, refuse (:class:`DomainInUse`) a domain in
        which a graph already runs; ``domain_id='auto'`` picks a free one.
    """

    def __init__(self, graph, run_dir, domain_id=None, observer=None, progress=True,
                 ready_timeout_s=60.0, strict=False, check_domain=True, respawn=False,
                 plan=None, host=None):
        self.graph = graph
        self.plan, self.host = plan, host
        if plan is not None:
            plan.check_host(host)
            if domain_id == 'auto':
                raise ConfigError('--domain-id auto cannot be used with a host plan (every '
                                  'host must use the same domain): give a number')
            ready_timeout_s = plan.start_timeout_s
        #: the processes this harness starts (a host plan's share of them, or all)
        self.local = [s.name for s in graph.nodes
                      if plan is None or plan.host_of(s.name) == host]
        self.has_clock = 'clock' in self.local
        self.discovery_server = None
        self._clock_seen, self._clock_ns, self._done = False, None, False
        self._next_remote = 0.0
        self.run_dir = run_dir
        self.log_dir = os.path.join(run_dir, 'logs')
        if domain_id is None:
            domain_id = int(os.environ.get('ROS_DOMAIN_ID', '0'))
        if domain_id == 'auto':
            domain_id = free_domain()
            print('ROS domain %d (free)' % domain_id, flush=True)
        self.domain_id = domain_id
        self.check_domain = check_domain
        self.env = None
        self.observer = observer or Observer()
        self.progress_enabled = progress
        self.ready_timeout_s = ready_timeout_s
        self.procs = {}
        #: the fault policy (:mod:`quad_bringup.supervision`): it decides, the harness acts
        self.sup = Supervisor(graph, self.observer, self.wall_s, strict, respawn)
        self._gone_pub = self._done_pub = None
        self._run_start = None
        self.interrupted = False
        self.context = None
        self.node = None
        self.executor = None
        self.ready = False

    # -- lifecycle -----------------------------------------------------------------------------
    def __enter__(self):
        """
        Start the graph.

        SIGINT (Ctrl-C) and SIGTERM (``timeout``, ``kill``) become a KeyboardInterrupt while
        the graph runs, so the processes are stopped as on Ctrl-C instead of being left
        running. The handler only notes the signal and :meth:`spin_once` raises it: raised
        inside a callback that rclpy's C++ executor runs it would come out as a RuntimeError.
        """
        self._old_term = self._old_int = None
        self._stop_signal = None
        if threading.current_thread() is threading.main_thread():
            self._old_term = signal.signal(signal.SIGTERM, self._note_signal)
            self._old_int = signal.signal(signal.SIGINT, self._note_signal)
        try:
            self.start()
        except BaseException:
            self.__exit__()
            raise
        return self

    def __exit__(self, *exc):
        """
        Stop the graph, also on an exception.

        A further SIGTERM does not cut that short; a further Ctrl-C kills what is left at once.
        """
        if self._old_term is not None:
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
            signal.signal(signal.SIGINT, self._kill_all)
        try:
            self.stop()
        finally:
            if self._old_term is not None:
                signal.signal(signal.SIGTERM, self._old_term)
                signal.signal(signal.SIGINT, self._old_int)
                self._old_term = self._old_int = None
        return False

    def _note_signal(self, signum, _frame):
        self._stop_signal = signum

    def _kill_all(self, *_):
        for p in self.procs.values():
            if p.poll() is None:
                p.signal(signal.SIGKILL)

    def start(self):
        """
        Create the run folder, the context and observer, start every process, announce.

        :returns: True when the observer's subscriptions matched in time.
        """
        discovery = self.plan.ros_env() if self.plan is not None else None
        if self.plan is not None and self.plan.discovery == 'server':
            if self.plan.server[0] == self.host:
                self._start_discovery_server()
            # the harness's own participant takes its profile from the environment the
            # process started with (formation_flight starts itself again with it,
            # quad_bringup.formation_flight._exec_with_discovery)
        self.context = domain_context(self.domain_id, discovery)
        self.node = rclpy.create_node('harness' if self.has_clock else 'harness_' + self.host,
                                      context=self.context)
        check_s = domain_check_s() if self.check_domain and self.has_clock else 0.0
        if check_s > 0.0:
            busy = graph_users(self.node, check_s)
            if self.plan is not None:   # the other hosts' nodes may be up already
                busy = [b for b in busy if b.startswith('/clock publisher')]
            if busy:
                raise DomainInUse(
                    'ROS domain %d already has a graph running (%s): nothing was started; '
                    'use --domain-id %d (free now) or --domain-id auto'
                    % (self.domain_id, ', '.join(busy[:6]) + (' ...' if len(busy) > 6 else ''),
                       free_domain(exclude=(self.domain_id,))))
        os.makedirs(self.log_dir, exist_ok=True)
        self.env = isolated_env(self.domain_id, participants=len(self.local) + 1,
                                profile_dir=self.log_dir, participant_xml=(
                                    self.plan.participant_xml() if self.plan else None))
        if self.plan is not None:
            self.env.update(self.plan.ros_env())
        self.executor = make_executor(context=self.context)
        self.executor.add_node(self.node)
        if not self.has_clock:          # another host runs the clock and watches the graph
            self._clock_sub = self.node.create_subscription(
                ClockMsg, names.CLOCK, self._on_clock, CLOCK_QOS)
            self._done_sub = self.node.create_subscription(
                ClockMsg, names.HARNESS_DONE, self._on_done, LATCHED_QOS)
            self._start_local()
            return True
        subs = self.observer.attach(self.node)
        self._diag_errors = {}
        self._by_ros = {r: sp.name for sp in self.graph.nodes for r in sp.ros_names()}
        self.node.create_subscription(DiagnosticArray, names.DIAGNOSTICS, self._on_diagnostics,
                                      STATUS_QOS)
        self._gone_pub = self.node.create_publisher(String, names.GRAPH_GONE, LATCHED_QOS)
        if self.plan is not None:
            # made now, so that every host has matched it long before the end is announced
            self._done_pub = self.node.create_publisher(ClockMsg, names.HARNESS_DONE,
                                                        LATCHED_QOS)
        self._start_local()
        end = time.monotonic() + self.ready_timeout_s
        while time.monotonic() < end and not (all(s.get_publisher_count() > 0 for s in subs)
                                              and not (self.plan and self.missing_nodes())):
            self.spin_once(0.05)
        self.ready = all(s.get_publisher_count() > 0 for s in subs)
        missing = self.missing_nodes()
        if self.plan is not None and (missing or not self.ready):
            raise StartTimeout('after %.0f s, node(s) of the host plan never appeared: %s'
                               % (self.ready_timeout_s, ', '.join(
                                   '%s (host %s)' % m for m in missing) or
                                  'none missing, but not every topic has a publisher'))
        self._ready_pub = self.node.create_publisher(Empty, names.HARNESS_READY, LATCHED_QOS)
        self._ready_pub.publish(Empty())
        return self.ready

    def _start_local(self):
        for spec in self.graph.nodes:
            if spec.name in self.local:
                self.procs[spec.name] = Process(spec.argv(), self.env,
                                                os.path.join(self.log_dir, spec.name + '.log'))

    def _start_discovery_server(self):
        exe = shutil.which('fast-discovery-server')
        argv = [exe] if exe else [shutil.which('fastdds') or 'fastdds', 'discovery']
        _, address, port = self.plan.server
        argv += ['-i', '0', '-l', address, '-p', str(port)]
        os.makedirs(self.log_dir, exist_ok=True)
        try:
            self.discovery_server = Process(argv, dict(os.environ), os.path.join(
                self.log_dir, 'discovery_server.log'))
        except OSError as exc:
            raise ConfigError('cannot start the Fast DDS discovery server (%s): %s'
                              % (' '.join(argv), exc))
        print('discovery server: %s (pid %d)' % (' '.join(argv), self.discovery_server.pid),
              flush=True)

    def missing_nodes(self):
        """
        Return the graph's ROS nodes (with their hosts) not in the domain's graph yet.

        :returns: list of (full name, host).
        """
        seen = {full_name(ns, n) for n, ns in self.node.get_node_names_and_namespaces()}
        return [(r, self.plan.host_of(s.name) if self.plan else 'local')
                for s in self.graph.nodes for r in s.ros_names() if r not in seen]

    def _on_diagnostics(self, msg):
        """
        Print a node's ERROR on ``/diagnostics`` as it happens, once per episode.

        The report's faults come from the bag (:func:`quad_analysis.formation_report.make_report`);
        this only says it while the graph flies (a graph that cannot keep up, a motors-off
        failsafe).
        """
        for st in msg.status:
            level = st.level[0] if isinstance(st.level, (bytes, bytearray)) else int(st.level)
            text = st.message if level >= ERROR else None
            if self._diag_errors.get(st.name) == text:
                continue
            self._diag_errors[st.name] = text
            if text is not None:
                print('FAULT at t=%.2f s: %s reports ERROR on /diagnostics: %s'
                      % (stamp_to_ns(msg.header.stamp) * 1e-9,
                         self._by_ros.get(st.name, st.name), text), flush=True)

    def _on_done(self, msg):
        self._done = True
        self._clock_ns = max(self._clock_ns or 0, stamp_to_ns(msg.clock))

    def _on_clock(self, msg):
        self._clock_ns = max(self._clock_ns or 0, stamp_to_ns(msg.clock))

    def run_host(self, on_spin=None):
        """
        On a host without the clock: keep this host's processes running until the flight ends.

        The flight has ended when the clock host's harness says so on
        :data:`quad_core.names.HARNESS_DONE` (after the last samples arrived), or when the
        clock or the clock host's harness node, once seen, has been gone for
        :data:`HOST_CLOCK_GONE_S` (the clock's host died or ended without a word reaching this
        host; a partition shorter than that is ridden out; a stray ``/clock`` publisher of
        something else does not keep this host running). A process of this host that dies is
        recorded (the clock's host sees its nodes leave the graph). Gives up after the plan's
        ``start_timeout_s`` without both.

        :param on_spin: optional callable ``on_spin(harness)`` after every spin.
        :returns: :class:`RunResult` (``clock_status`` 0 when the flight ended normally, 1
            when the clock never appeared).
        :raises StartTimeout: when the clock never appeared.
        """
        start = self._run_start = time.monotonic()
        lost_since = None
        interrupted = False
        harness, next_look = False, start
        try:
            while not self._done:
                self.spin_once(0.05)
                if on_spin is not None:
                    on_spin(self)
                self.check()
                now = time.monotonic()
                if now >= next_look:
                    next_look = now + HOST_LOOK_PERIOD_S
                    harness = ('harness', '/') in self.node.get_node_names_and_namespaces()
                if harness and self.node.count_publishers(names.CLOCK) > 0:
                    self._clock_seen, lost_since = True, None
                elif self._clock_seen:
                    lost_since = lost_since or now
                    if now - lost_since > HOST_CLOCK_GONE_S:
                        print('host %s: the clock or the harness of host %s has been gone '
                              'for %.0f s: ending' % (self.host, self.plan.report_host,
                                                      HOST_CLOCK_GONE_S), flush=True)
                        break
                elif now - start > self.ready_timeout_s:
                    raise StartTimeout('after %.0f s, the clock and the harness of host %s '
                                       'never appeared' % (self.ready_timeout_s,
                                                           self.plan.report_host))
                if self.local and all(p.poll() is not None for p in self.procs.values()):
                    break
        except KeyboardInterrupt:
            interrupted = self.interrupted = True
        return RunResult(time.monotonic() - start, (self._clock_ns or 0) * 1e-9, 0,
                         faults=list(self.faults), interrupted=interrupted)

    def stop(self, timeout_s=5.0):
        """
        Stop every process, role by role in :data:`quad_bringup.graph.STOP_ORDER`.

        The processes of one role are signalled together (after a Ctrl-C: the clock, then
        every other process at once, so that all are stopped within 2 s); then the
        observer node is destroyed and the context shut down.

        :param timeout_s: wait per signal stage.
        :returns: dict name -> exit status.
        """
        status = {}
        if self._done_pub is not None and self.node is not None:
            # the other hosts stop their nodes (reliable, latched: a host cut off now gets it
            # when it joins again, or ends by itself once the clock has gone)
            # (with the flight's last time as this host saw it: behind a lossy link the last
            # ticks of /clock can reach another host after this message)
            end = ClockMsg()
            ns_to_stamp(self.observer.t_ns or 0, end.clock)
            self._done_pub.publish(end)
            self._done_pub.wait_for_all_acked(Duration(seconds=HOST_DONE_ACK_S))
            self._done_pub = None
        groups = self.graph.stop_groups()
        waits = timeout_s
        if self.interrupted:
            # the user is waiting (2 s at most): every process at once, the clock first in
            # line (nothing advances any more), the recorder with them (it writes what it
            # holds as it stops); one deadline, then SIGTERM, then SIGKILL (19 processes
            # tearing down on 2 cores took 2.1-2.5 s when each stage waited for all)
            groups = [sorted((n for g in groups for n in g), key=lambda n: n != 'clock')]
            waits = INTERRUPTED_STOP_WAITS_S
        for group in groups:
            procs = {n: self.procs[n] for n in group if n in self.procs}
            by_pid = stop_all(procs.values(), waits)
            status.update({n: by_pid[p.pid] for n, p in procs.items()})
        if self.discovery_server is not None:
            stop_all([self.discovery_server], waits)
            self.discovery_server = None
        # the executor first: it holds the node and the context, and an executor left alive
        # kept the harness's DDS participant (and its threads) after the run, so that a later
        # harness in the same process and domain saw '/harness' as a graph already running
        faulthandler.dump_traceback_later(TEARDOWN_HANG_S, exit=True)
        try:
            if self.executor is not None:
                if self.node is not None:
                    self.executor.remove_node(self.node)
                self.executor.shutdown()
                self.executor = None
            if self.node is not None:
                self.node.destroy_node()
                self.node = None
            if self.context is not None:
                rclpy.try_shutdown(context=self.context)
                self.context = None
        finally:
            faulthandler.cancel_dump_traceback_later()
        return status

    # -- running -------------------------------------------------------------------------------
    def spin_once(self, timeout_s=0.05):
        """
        Spin the observer node once.

        :param timeout_s: longest wait.
        :raises KeyboardInterrupt: once SIGINT or SIGTERM came (see :meth:`__enter__`).
        """
        self.executor.spin_once(timeout_sec=timeout_s)
        if getattr(self, '_stop_signal', None) is not None:
            signum, self._stop_signal = self._stop_signal, None
            raise KeyboardInterrupt('signal %d' % signum)

    def spin_until(self, cond, timeout_s):
        """
        Spin until ``cond()`` holds or ``timeout_s`` passes.

        :param cond: callable.
        :param timeout_s: wall seconds.
        :returns: ``cond()`` at the end.
        """
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and not cond():
            self.spin_once(0.05)
        return cond()

    def signal(self, name, sig):
        """
        Send ``sig`` to a process on purpose (it may then exit without being an error).

        :param name: process name.
        :param sig: signal number.
        """
        self.sup.signal_sent(name, sig)
        self.procs[name].signal(sig)

    def wall_s(self):
        """
        Return the wall seconds since :meth:`run` began (the ``wall_s`` of the faults).

        :returns: float or None before the run.
        """
        return None if self._run_start is None else time.monotonic() - self._run_start

    @property
    def faults(self):
        """Return the run's faults so far (:class:`quad_bringup.supervision.Supervisor`)."""
        return self.sup.faults

    @property
    def gone(self):
        """Return the full names of the nodes gone now."""
        return self.sup.gone

    def check(self, tail_chars=3000):
        """
        Apply the fault policy to processes that exited (the clock's exit is the run's end).

        Each such process is recorded once as a fault and its nodes are announced on
        ``/graph/gone``; with ``respawn`` it is started again.

        :param tail_chars: how much of the dead process's log a strict harness includes.
        :raises ProcessDied: (``strict`` only) naming an unasked dead process, with its log's
            end.
        """
        statuses = {n: p.poll() for n, p in self.procs.items()}
        dead = self.sup.new_exits(statuses)
        if not dead:
            return
        again = self.sup.exited(dead, statuses,
                                lambda n: self.procs[n].log_text()[-tail_chars:])
        self._announce_gone()
        for n in again:
            self._respawn(n)

    def _announce_gone(self):
        """Publish the nodes that are gone now on ``/graph/gone`` (the clock's host only)."""
        if self._gone_pub is not None:
            self._gone_pub.publish(String(data=encode_gone(self.gone)))

    def _endpoints(self, name):
        """Return the publisher endpoint ids of the nodes of process ``name``."""
        out = set()
        for full in self.graph.node(name).ros_names():
            ns, _, node = full.rpartition('/')
            try:
                topics = self.node.get_publisher_names_and_types_by_node(node, ns or '/')
            except Exception:   # the node is not (or no longer) in the graph
                continue
            for topic, _ in topics:
                out.update(bytes(i.endpoint_gid) for i in
                           self.node.get_publishers_info_by_topic(topic)
                           if full_name(i.node_namespace, i.node_name) == full)
        return out

    def _respawn(self, name):
        old = self.procs[name]
        old.close()
        before = self._endpoints(name)
        self.procs[name] = Process(old.argv, self.env, old.log_path, append=True)
        self.sup.respawned(name, self.procs[name].pid, before)

    def _check_respawned(self):
        for name in list(self.sup.respawning):
            running = self.procs[name].poll() is None
            if self.sup.publishing(name, running, self._endpoints(name) if running else set()):
                self._announce_gone()

    def _check_remote(self):
        """
        Look for the processes of other hosts: whose nodes left the graph, and came back.

        (Their publishers, not node names: a participant found again does not always send its
        node names again; the lease after which they leave: :data:`quad_bringup.hosts.LEASE_S`.)
        """
        changed = False
        for spec in self.graph.nodes:
            if spec.name not in self.local:
                here = all(self.node.count_publishers(t) > 0 for t in published_topics(spec))
                changed = self.sup.remote(spec, here, self.plan.host_of(spec.name)) or changed
        if changed:
            self._announce_gone()

    def _check_stopped(self, stopped_groups):
        for name, p in self.procs.items():
            if p.poll() is None:
                self.sup.stop_state(name, p.pid in stopped_groups)

    def _check_clock(self, sim_end_ns):
        self.sup.clock_ended(self.procs['clock'].poll(), self.observer.t_ns, sim_end_ns)

    def clock_running(self):
        """Return whether the clock process is still running."""
        return self.procs['clock'].poll() is None

    def run(self, timeout_s=None, on_spin=None, drain_s=2.0):
        """
        Spin until the clock exits, checking liveness and printing progress.

        :param timeout_s: optional longest wall time (then the run stops early).
        :param on_spin: optional callable ``on_spin(harness)`` after every spin (tests use it
            to inject faults through :meth:`signal`).
        :param drain_s: longest wall wait after the clock's exit for the final samples.
        :returns: :class:`RunResult`.
        """
        obs = self.observer
        start = self._run_start = time.monotonic()
        end_ns = int(round(self.graph.duration_s * 1e9))
        st = {'wall0': None, 't0': None, 'cpu0': 0.0, 'proc0': {}, 'proc1': {}}
        interrupted = False
        try:
            self._run_loop(st, start, timeout_s, on_spin)
        except KeyboardInterrupt:       # Ctrl-C, or SIGTERM (see __enter__): report what flew
            interrupted = self.interrupted = True
            print('interrupted at t=%s s: stopping every node'
                  % ('-' if obs.t_ns is None else '%.2f' % (obs.t_ns * 1e-9)), flush=True)
        wall0 = st['wall0']
        wall = time.monotonic() - wall0 if wall0 is not None else 0.0
        cpu = time.process_time() - st['cpu0'] if wall0 is not None else 0.0
        sim = ((obs.t_ns or 0) - (st['t0'] or 0)) * 1e-9
        if not interrupted:
            if self.clock_running() or self.procs['clock'].poll() == 0:
                # the clock finished (or the run timed out): its last samples are on the way
                self.spin_until(lambda: obs.complete(end_ns), drain_s)
            if not self.clock_running():
                self.check()
                self._check_clock(end_ns - 100_000_000)  # its last tick may be 0.1 s unseen
        proc0, proc1 = st['proc0'], st['proc1']
        return RunResult(wall, sim, self.procs['clock'].poll(), cpu,
                         {n: proc1[n] - proc0.get(n, proc1[n]) for n in proc1},
                         list(self.faults), interrupted)

    def _run_loop(self, st, start, timeout_s, on_spin):
        obs = self.observer
        next_print = next_check = next_cpu = 0.0
        window = collections.deque(maxlen=6)     # (wall, sim ns) of the last progress lines
        while True:
            now = time.monotonic()
            if now >= next_check:       # process liveness at 20 Hz of wall time, not per spin
                next_check = now + 0.05
                if not self.clock_running():
                    break
                self.check()
                if self.sup.respawning:
                    self._check_respawned()
                if self.plan is not None and now >= self._next_remote:
                    self._next_remote = now + 0.25
                    self._check_remote()
            if st['wall0'] is not None and now >= next_cpu:
                next_cpu = now + 0.5
                self._check_stopped(self._sample_cpu(st['proc1']))
                st['proc0'] = st['proc0'] or dict(st['proc1'])
            if timeout_s is not None and now - start > timeout_s:
                break
            self.spin_once(0.05)
            if on_spin is not None:
                on_spin(self)
            t_ns = obs.t_ns
            if t_ns is None:
                continue
            if st['wall0'] is None:
                st['wall0'], st['t0'] = time.monotonic(), t_ns
                st['cpu0'] = time.process_time()
            t = t_ns * 1e-9
            if self.progress_enabled and t >= next_print:
                next_print += obs.progress_period_s
                window.append((time.monotonic(), t_ns))
                (w_a, s_a), (w_b, s_b) = window[0], window[-1]
                # real-time factor over the last few lines (not since the start, where the
                # first ticks come out at once): the first line has nothing to measure yet
                rtf = (s_b - s_a) * 1e-9 / (w_b - w_a) if w_b > w_a else None
                print(obs.progress(t, rtf), flush=True)

    def _sample_cpu(self, latest):
        stopped = set()
        by_group = cpu_seconds_by_group(stopped)
        for name, p in self.procs.items():
            if p.pid in by_group:
                latest[name] = by_group[p.pid]
        return stopped

    def log_text(self, name):
        """
        Return what process ``name`` printed so far.

        :param name: process name.
        :returns: str.
        """
        return self.procs[name].log_text()

"""
The one harness that runs a node-graph description (:mod:`quad_bringup.graph`).

Every flight, the benchmark and every integration test run their graph through
:class:`Harness`::

    graph = formation_graph(duration_s=20.0, bag_dir='runs/x/bag')
    with Harness(graph, 'runs/x', observer=FormationObserver(...)) as h:
        result = h.run()

What it does, in this order:

0. Fast DDS shared memory that processes gone left in ``/dev/shm`` is removed
   (:mod:`quad_bringup.shm`; the count is printed);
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
   then SIGTERM, then SIGKILL), observer node destroyed, context shut down; after a Ctrl-C,
   a SIGTERM or a failed start all of it within :data:`SHUTDOWN_S` of it.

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

import os
import signal
import time

import rclpy
from rosgraph_msgs.msg import Clock as ClockMsg
from diagnostic_msgs.msg import DiagnosticArray
from std_msgs.msg import Empty, String

from quad_core import names
from quad_core.errors import StartTimeout
from quad_core.liveness import encode_gone, node_names_in_domain
from quad_core.node_utils import make_executor
from quad_core.qos import LATCHED_QOS, STATUS_QOS

from .domains import (close_context, close_soon, domain_context, publisher_endpoints,
                      refuse_busy_domain, resolve_domain)
from .graph import start_timeout_s
from .host_share import HostShare, announce_end, remote_presence, start_discovery_server
from .hosts import missing_nodes
from . import shm
from .interrupts import StopSignals
from .procs import Process, isolated_env, stop_all, stop_by_group
from .progress import DiagnosticsEcho
from .run_loop import FlightRun, Observer, RunResult
from .supervision import Supervisor

__all__ = ['Harness', 'Observer', 'RunResult', 'INTERRUPTED_STOP_WAITS_S']

#: waits (s) after SIGINT, SIGTERM and SIGKILL when a run is interrupted (README, "Failure
#: behaviour": every node stopped within 2 s of a Ctrl-C)
INTERRUPTED_STOP_WAITS_S = (1.3, 0.3, 0.3)
#: after a Ctrl-C or SIGTERM, or a start that failed: every process stopped and the harness's
#: own context closed within this many seconds of it, whatever state rclpy or DDS is in
#: (past it :func:`quad_bringup.domains.close_context` ends the process)
SHUTDOWN_S = 10.0
#: exit status of a process whose teardown hung after a Ctrl-C or SIGTERM (128 + SIGINT)
INTERRUPTED_STATUS = 130


class Harness:
    """
    Runs a :class:`quad_bringup.graph.GraphSpec`; see the module docstring.

    :param graph: the description.
    :param run_dir: run folder (created; logs in ``logs/``).
    :param domain_id: ROS domain (default: the environment's ``ROS_DOMAIN_ID``, or 0;
        ``'auto'``: a free one).
    :param observer: an :class:`Observer`, or None for a bare one.
    :param progress: print progress lines.
    :param ready_timeout_s: longest wait for the observer's subscriptions to match (default:
        :func:`quad_bringup.graph.start_timeout_s` of the graph's size; a host plan's
        ``start_timeout_s``).
    :param strict: raise :class:`quad_core.errors.ProcessDied` when a process other than the
        clock exits unasked, instead of the fault policy.
    :param check_domain: before starting anything, refuse (:class:`DomainInUse`) a domain in
        which a graph already runs.
    :param respawn: start a dead process again (:mod:`quad_bringup.supervision`).
    :param plan: a :class:`quad_bringup.hosts.HostPlan`, or None (every process here).
    :param host: this host of the plan.
    """

    def __init__(self, graph, run_dir, domain_id=None, observer=None, progress=True,
                 ready_timeout_s=None, strict=False, check_domain=True, respawn=False,
                 plan=None, host=None):
        self.graph, self.plan, self.host = graph, plan, host
        self.domain_id, self.check_domain = resolve_domain(domain_id, plan), check_domain
        if plan is not None:
            plan.check_host(host)
            ready_timeout_s = plan.start_timeout_s
        elif ready_timeout_s is None:
            ready_timeout_s = start_timeout_s(len(graph.nodes) + 1)
        #: the processes this harness starts (a host plan's share of them, or all)
        self.local = [s.name for s in graph.nodes
                      if plan is None or plan.host_of(s.name) == host]
        self.has_clock = 'clock' in self.local
        self.run_dir, self.log_dir = run_dir, os.path.join(run_dir, 'logs')
        self.observer = observer or Observer()
        self.progress_enabled, self.ready_timeout_s = progress, ready_timeout_s
        # (started_at: monotonic s when start() began, for RunResult.start_s)
        self.procs, self.env, self.discovery_server, self.started_at = {}, None, None, None
        #: the fault policy (:mod:`quad_bringup.supervision`): it decides, the harness acts
        self.sup = Supervisor(graph, self.observer, self.wall_s, strict, respawn)
        self._gone_pub = self._done_pub = self._share = None
        self._run_start, self._next_remote = None, 0.0
        self.interrupted = self.ready = False
        self.context = self.node = self.executor = self.shm_removed = None
        #: the graph's nodes still in the domain when its context's teardown began (None:
        #: the teardown left for the end of the entry point, quad_bringup.domains.close_soon)
        self.left_behind = None
        self.signals = StopSignals()

    # -- lifecycle -----------------------------------------------------------------------------
    def __enter__(self):
        """
        Start the graph; from now on SIGINT and SIGTERM stop it as a Ctrl-C does.

        (:class:`quad_bringup.interrupts.StopSignals`: the processes are stopped instead of
        being left running; after a signal during the start, or a start that failed, as
        after a Ctrl-C, within :data:`SHUTDOWN_S`.)
        """
        self.signals.install()
        try:
            self.start()
        except BaseException:
            self.interrupted = self.signals.note_failure()
            self.__exit__()
            raise
        return self

    def __exit__(self, *exc):
        """Stop the graph, also on an exception (a further Ctrl-C kills what is left)."""
        self.signals.closing(lambda: [p.signal(signal.SIGKILL) for p in self.procs.values()
                                      if p.poll() is None])
        try:
            self.stop()
        finally:
            self.signals.restore()
        return False

    def start(self):
        """
        Create the run folder, the context and observer, start every process, announce.

        :returns: True when the observer's subscriptions matched in time.
        :raises DomainInUse: (``check_domain``) a graph already runs in the domain.
        :raises StartTimeout: (a host plan) a node of the plan never appeared.
        """
        plan = self.plan
        self.started_at = time.monotonic()
        self.shm_removed = shm.remove_stale(say=True)   # Fast DDS files dead processes left
        if plan is not None and plan.discovery == 'server' and plan.server[0] == self.host:
            # (the harness's own participant takes its profile from the environment the
            # process started with: quad_bringup.formation_flight._exec_with_discovery)
            self.discovery_server = start_discovery_server(plan, self.log_dir)
        # (a localhost plan's harness: this host's discovery, as without a plan)
        self.context = domain_context(self.domain_id, plan.ros_env() if plan and
                                      plan.discovery != 'localhost' else None)
        self.node = rclpy.create_node('harness' if self.has_clock else 'harness_' + self.host,
                                      context=self.context)
        if self.check_domain and self.has_clock:
            refuse_busy_domain(self.node, self.domain_id, plan)
        os.makedirs(self.log_dir, exist_ok=True)
        self.env = isolated_env(self.domain_id, participants=len(self.local) + 1,
                                profile_dir=self.log_dir,
                                participant_xml=plan.participant_xml() if plan else None)
        if plan is not None:
            self.env.update(plan.ros_env())
        self.executor = make_executor(context=self.context)
        self.executor.add_node(self.node)
        if not self.has_clock:          # another host runs the clock and watches the graph
            self._share = HostShare(self)
            self._start_local()
            return True
        subs = self.observer.attach(self.node)
        self.node.create_subscription(DiagnosticArray, names.DIAGNOSTICS,
                                      DiagnosticsEcho(self.graph), STATUS_QOS)
        self._gone_pub = self.node.create_publisher(String, names.GRAPH_GONE, LATCHED_QOS)
        if plan is not None:
            # made now, so that every host has matched it long before the end is announced
            self._done_pub = self.node.create_publisher(ClockMsg, names.HARNESS_DONE,
                                                        LATCHED_QOS)
        self._start_local()
        self.spin_until(lambda: all(s.get_publisher_count() > 0 for s in subs) and not (
            plan and self.missing_nodes()), self.ready_timeout_s)
        self.ready = all(s.get_publisher_count() > 0 for s in subs)
        missing = self.missing_nodes() if plan else []
        if plan is not None and (missing or not self.ready):
            raise StartTimeout('after %.0f s, node(s) of the host plan never appeared: %s'
                               % (self.ready_timeout_s, ', '.join(
                                   '%s (host %s)' % m for m in missing) or
                                  'none missing, but not every topic has a publisher'))
        self.node.create_publisher(Empty, names.HARNESS_READY, LATCHED_QOS).publish(Empty())
        return self.ready

    def _start_local(self):
        for spec in self.graph.nodes:
            if spec.name in self.local:
                self.procs[spec.name] = Process(spec.argv(), self.env,
                                                os.path.join(self.log_dir, spec.name + '.log'))

    def started_node_names(self):
        """
        Return the full ROS names of the nodes of the processes this harness started.

        :returns: list of str.
        """
        return [r for s in self.graph.nodes if s.name in self.procs for r in s.ros_names()]

    def missing_nodes(self):
        """
        Return the graph's ROS nodes (with their hosts) not in the domain's graph yet.

        :returns: list of (full name, host).
        """
        return missing_nodes(self.graph, self.plan, node_names_in_domain(self.node))

    def stop(self, timeout_s=5.0):
        """
        Stop every process, role by role in :data:`quad_bringup.graph.STOP_ORDER`.

        The processes of one role are signalled together (after a Ctrl-C: the clock, then
        every other process at once, all stopped within 2 s); then the observer node is
        destroyed and the context shut down (after a Ctrl-C within :data:`SHUTDOWN_S`).

        :param timeout_s: wait per signal stage.
        :returns: dict name -> exit status.
        """
        if self._done_pub is not None and self.node is not None:
            announce_end(self._done_pub, self.observer.t_ns or 0)   # the other hosts stop
            self._done_pub = None
        # (after a Ctrl-C the user is waiting, 2 s at most: one deadline for all)
        waits = INTERRUPTED_STOP_WAITS_S if self.interrupted else timeout_s
        status = stop_by_group(self.procs, self.graph.stop_groups(self.interrupted), waits)
        if self.discovery_server is not None:
            stop_all([self.discovery_server], waits)
            self.discovery_server = None
        if self.interrupted:
            # (no wait for the processes to leave the domain: the user waits; a hang ends the
            # process with INTERRUPTED_STATUS within SHUTDOWN_S all the same)
            self.left_behind = close_context(self.executor, self.node, self.context,
                                             self.signals.left(SHUTDOWN_S), INTERRUPTED_STATUS)
        else:
            # (the teardown once its processes have left the domain: domains.LEAVE_WAIT_S)
            self.left_behind = close_soon(self.executor, self.node, self.context,
                                          self.started_node_names())
        self.executor = self.node = self.context = None
        return status

    # -- running -------------------------------------------------------------------------------
    def spin_once(self, timeout_s=0.05):
        """
        Spin the observer node once.

        :param timeout_s: longest wait.
        :raises KeyboardInterrupt: once SIGINT or SIGTERM came (see :meth:`__enter__`).
        """
        self.executor.spin_once(timeout_sec=timeout_s)
        self.signals.raise_pending()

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
        """Return the wall seconds since :meth:`run` began (faults' ``wall_s``; None before)."""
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
            old = self.procs[n]
            old.close()
            before = publisher_endpoints(self.node, self.graph.node(n).ros_names())
            self.procs[n] = Process(old.argv, self.env, old.log_path, append=True)
            self.sup.respawned(n, self.procs[n].pid, before)

    def _announce_gone(self):
        """Publish the nodes that are gone now on ``/graph/gone`` (the clock's host only)."""
        if self._gone_pub is not None:
            self._gone_pub.publish(String(data=encode_gone(self.gone)))

    def watch(self, now):
        """
        Apply the fault policy (:meth:`check`), and see respawned and remote nodes come back.

        :param now: monotonic s (the other hosts are looked for every 0.25 s).
        """
        self.check()
        for name in list(self.sup.respawning):
            running = self.procs[name].poll() is None
            ends = publisher_endpoints(self.node, self.graph.node(name).ros_names()) \
                if running else set()
            if self.sup.publishing(name, running, ends):
                self._announce_gone()
        if self.plan is not None and now >= self._next_remote:
            self._next_remote = now + 0.25
            changed = [self.sup.remote(spec, here, self.plan.host_of(spec.name))
                       for spec, here in remote_presence(self.node, self.graph, self.local)]
            if any(changed):
                self._announce_gone()

    def run_host(self, on_spin=None):
        """
        On a host without the clock: run this host's share until the flight ends.

        :param on_spin: optional callable ``on_spin(harness)`` after every spin.
        :returns: :class:`RunResult` (``clock_status`` 0).
        :raises StartTimeout: when the clock never appeared (:class:`HostShare`).
        """
        self._run_start = time.monotonic()
        wall, sim, interrupted = self._share.run(on_spin)
        self.interrupted = self.interrupted or interrupted
        return RunResult(wall, sim, 0, faults=list(self.faults), interrupted=interrupted)

    def run(self, timeout_s=None, on_spin=None, drain_s=2.0):
        """
        Spin until the clock exits, checking liveness and printing progress.

        :param timeout_s: optional longest wall time (then the run stops early).
        :param on_spin: optional callable ``on_spin(harness)`` after every spin (tests use it
            to inject faults through :meth:`signal`).
        :param drain_s: longest wall wait after the clock's exit for the final samples.
        :returns: :class:`quad_bringup.run_loop.RunResult`.
        """
        self._run_start = time.monotonic()
        return FlightRun(self, timeout_s, on_spin).run(drain_s)

    def log_text(self, name):
        """Return what process ``name`` printed so far (str)."""
        return self.procs[name].log_text()

"""
The ROS domains of the graphs (no process started here).

An rclpy context in one, discovery kept to the machine, and its teardown; whether a graph
already runs in a domain; a free domain for ``--domain-id auto``; a node's publishers.
"""

import ctypes
import faulthandler
import functools
import os
import sys
import time

import rclpy

from quad_core import names
from quad_core.config import ConfigError
from quad_core.errors import DomainInUse
from quad_core.liveness import full_name, node_names_in_domain

from .procs import OWN_PROFILE_NAMES, PROFILES_ENV, harness_profile_path


#: how long a flight listens for another graph in its domain before it starts anything (wall
#: s; 0.5 s, 1.5 s and 2.5 s each missed a graph's /clock publisher once in a full test suite
#: on a loaded 2-core machine: a participant whose first announcements were not heard is
#: found at its next periodic one, every 3 s in Fast DDS)
DOMAIN_CHECK_S = 3.5

#: environment variable: how long that check listens instead (wall s; 0: no check), for a
#: caller that gives every flight a domain nobody else uses (the test suite, whose
#: ``domain_id`` fixture hands out a fresh one per test; the check has tests of its own)
DOMAIN_CHECK_ENV = 'QUAD_DOMAIN_CHECK_S'

#: longest wall time (s) a context's teardown (executor, node, context) may take: in 3 of
#: about 35 test-suite runs rclpy's ``Publisher.destroy`` never returned, inside Fast DDS
#: (a likely cause and what avoids it: quad_bringup.procs.UDP_LOCALHOST_DESCRIPTORS); once
#: more with that profile (UDP alone), in an agent terminal of a host plan after its flight,
#: while the other terminals left (CI, 2026-12-18), so it has another cause as well. Past
#: this the process writes every thread's traceback to stderr and ends; a flight tool closes
#: its contexts after its output is written (:func:`closes_contexts_last`)
TEARDOWN_HANG_S = 60.0

#: node names of this workspace's graphs: one of them (or a /clock publisher) in a domain means
#: a graph runs there
GRAPH_NODE_NAMES = ('sim_clock', 'recorder', 'sim_node', 'controller_node', 'estimator_node',
                    'leader_node', 'topology_node', 'harness')


def domain_context(domain_id, discovery=None):
    """
    Return an initialised rclpy context in ``domain_id``, discovery on this host.

    Discovery on this host (the default, or a host plan's ``localhost``) goes over UDP on
    127.0.0.1 alone: :data:`quad_bringup.procs.GRAPH_PROFILE`, no shared memory (why: there),
    unless the caller's environment names a Fast DDS profile of its own (one of this
    workspace's graph profiles does not count: :data:`quad_bringup.procs.OWN_PROFILE_NAMES`).
    (Fast DDS reads its default profile once per process, at the first participant: the
    profile holds for every context of the process.)

    :param domain_id: ROS domain.
    :param discovery: environment variables that set the discovery instead (a host plan's,
        :meth:`quad_bringup.hosts.HostPlan.ros_env`); default: this host only.
    :returns: rclpy Context.
    """
    close_pending()                 # a harness of the same process before this one
    context = rclpy.context.Context()
    # rcl and Fast DDS read these at init; the harness's own participant is created before
    # the graph's and so gets a low participant id, which every process announces itself to
    wanted = discovery or {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    own = os.path.basename(os.environ.get(PROFILES_ENV, '')) in ('',) + OWN_PROFILE_NAMES
    if wanted.get('ROS_AUTOMATIC_DISCOVERY_RANGE') == 'LOCALHOST' and own:
        # kept in this process's environment: Fast DDS reads it at the process's first
        # participant, which rmw_fastrtps makes with the first node, after init (a graph's
        # processes get their own, quad_bringup.procs.isolated_env); SYSTEM_DEFAULT:
        # rmw_fastrtps takes the profile's transports as they are
        os.environ[PROFILES_ENV] = harness_profile_path()
        wanted = dict(wanted, ROS_AUTOMATIC_DISCOVERY_RANGE='SYSTEM_DEFAULT')
    before = {k: os.environ.get(k) for k in wanted}
    os.environ.update(wanted)
    try:
        rclpy.init(context=context, domain_id=domain_id)
    finally:
        for k, v in before.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return context


def graph_users(node, wait_s=0.5):
    """
    Return the signs that a graph already runs in ``node``'s domain.

    Nodes of this workspace's graphs and /clock publishers, as full names; DDS discovery
    fills the graph in the background, and on one host it answers within milliseconds.

    :param node: an rclpy node in the domain (itself not counted).
    :param wait_s: how long to listen.
    :returns: sorted list of str.
    """
    own = full_name(node.get_namespace(), node.get_name())
    end = time.monotonic() + wait_s
    while True:
        found = [full_name(ns, n) for n, ns in node.get_node_names_and_namespaces()
                 if n in GRAPH_NODE_NAMES]
        if own in found:
            found.remove(own)           # once: another harness has the same name
        found += ['/clock publisher ' + full_name(i.node_namespace, i.node_name)
                  for i in node.get_publishers_info_by_topic(names.CLOCK)]
        if found or time.monotonic() >= end:
            return sorted(set(found))
        time.sleep(0.05)


#: environment variable naming the domains ``--domain-id auto`` may take, ``FIRST-LAST``
#: (default 1-101): on a machine shared with other graphs (or a test session running two at
#: once), each user can keep to a range of its own
AUTO_DOMAINS_ENV = 'QUAD_AUTO_DOMAINS'


def domain_check_s():
    """
    Return how long a flight listens for another graph in its domain (:data:`DOMAIN_CHECK_S`).

    :returns: float (s; 0: no check).
    :raises ConfigError: for a malformed :data:`DOMAIN_CHECK_ENV`.
    """
    text = os.environ.get(DOMAIN_CHECK_ENV, '')
    if not text:
        return DOMAIN_CHECK_S
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not 0.0 <= value < 60.0:
        raise ConfigError('%s must be a number of seconds in [0, 60) (got %r)'
                          % (DOMAIN_CHECK_ENV, text))
    return value


def auto_domains():
    """
    Return the domain ids ``--domain-id auto`` may take (:data:`AUTO_DOMAINS_ENV`).

    :returns: range.
    :raises ConfigError: for a malformed value.
    """
    text = os.environ.get(AUTO_DOMAINS_ENV, '1-101')
    try:
        lo, hi = (int(x) for x in text.split('-'))
    except ValueError:
        raise ConfigError('%s must be FIRST-LAST (got %r)' % (AUTO_DOMAINS_ENV, text))
    if not 0 <= lo <= hi <= 232:
        raise ConfigError('%s must lie in 0-232 (got %r)' % (AUTO_DOMAINS_ENV, text))
    return range(lo, hi + 1)


def free_domain(exclude=(), wait_s=0.5):
    """
    Return a ROS domain id in which no graph runs, probing :func:`auto_domains` in turn.

    :param exclude: ids not to take.
    :param wait_s: listening time per probe.
    :returns: int.
    :raises DomainInUse: when every domain is taken.
    """
    ids = auto_domains()
    start = os.getpid() % len(ids)
    for k in range(len(ids)):
        d = ids[(start + k) % len(ids)]
        if d in exclude:
            continue
        context = domain_context(d)
        try:
            node = rclpy.create_node('harness_probe', context=context)
            busy = graph_users(node, wait_s)
            node.destroy_node()
        finally:
            rclpy.try_shutdown(context=context)
        if not busy:
            return d
    raise DomainInUse('no free ROS domain in %d-%d' % (ids[0], ids[-1]))


#: before the harness's own context is torn down, the longest wait (wall s) for its graph's
#: processes to leave the domain: Fast DDS 2.14 can deadlock when an entity is destroyed while
#: its event thread serves a timer that needs a lock the destroying thread holds (removing a
#: participant that left, whose lease ran out, a heartbeat to its readers; eProsima/Fast-DDS
#: issues 6193 and 6502: ``ResourceEvent::unregister_timer`` waits for that thread); every
#: hang seen here came while graph processes were leaving. A process that exits cleanly leaves
#: at once; a killed one when its lease (Fast DDS's default, 20 s) runs out.
LEAVE_WAIT_S = 22.0


def wait_left(node, node_names, timeout_s=LEAVE_WAIT_S):
    """
    Wait until none of the nodes ``node_names`` is in ``node``'s domain any more.

    (rmw's discovery threads keep the graph up to date: no spinning needed.)

    :param node: an rclpy node in the domain.
    :param node_names: full ROS node names.
    :param timeout_s: longest wait (wall s).
    :returns: sorted list of the names still there at the end (empty: all gone).
    """
    wanted = set(node_names)
    end = time.monotonic() + max(timeout_s, 0.0)
    while True:
        there = wanted & node_names_in_domain(node)
        if not there or time.monotonic() >= end:
            return sorted(there)
        time.sleep(0.02)


def close_context(executor, node, context, deadline_s=TEARDOWN_HANG_S, hang_status=1,
                  leave=(), leave_wait_s=LEAVE_WAIT_S):
    """
    Shut down an executor, destroy its node and shut the context down, within a deadline.

    First the graph's nodes ``leave`` are given time to leave the domain (:func:`wait_left`,
    at most ``leave_wait_s`` and half the deadline; :data:`LEAVE_WAIT_S` says why). Then the
    executor: it holds the node and the context, and an executor left alive kept the node's
    DDS participant (and its threads) after a run, so that a later harness in the same
    process and domain saw '/harness' as a graph already running. Past ``deadline_s`` the
    process writes every thread's traceback to stderr and ends with ``hang_status``
    (:func:`exit_later`: a C thread, it acts whatever the blocked call holds, the GIL
    included; see :data:`TEARDOWN_HANG_S`).

    :param executor: rclpy executor or None.
    :param node: rclpy node or None.
    :param context: rclpy Context or None.
    :param deadline_s: longest wall time (s).
    :param hang_status: the process's exit status should the teardown hang.
    :param leave: full names of the nodes to wait for (the harness's graph).
    :param leave_wait_s: longest wait for them (s).
    :returns: sorted list of the nodes of ``leave`` still in the domain at the teardown.
    """
    deadline_s = max(deadline_s, 0.1)
    sys.stdout.flush()
    sys.stderr.flush()
    faulthandler.dump_traceback_later(deadline_s, exit=False)
    timer = exit_later(deadline_s + HANG_EXIT_AFTER_DUMP_S, hang_status)
    left = []
    try:
        if node is not None and leave:
            t0 = time.monotonic()
            try:
                left = wait_left(node, leave, min(leave_wait_s, deadline_s / 2))
            except Exception as exc:        # (a context no longer valid: tear down all the same)
                print('[teardown] could not read the graph (%s), the teardown goes on' % exc,
                      file=sys.stderr)
            if left:
                print('[teardown] %d node(s) of the graph still in the domain after %.1f s, '
                      'the teardown goes on: %s' % (len(left), time.monotonic() - t0,
                                                    ' '.join(left[:4])), file=sys.stderr)
                sys.stderr.flush()
        if executor is not None:
            if node is not None:
                executor.remove_node(node)
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        if context is not None:
            rclpy.try_shutdown(context=context)
    finally:
        faulthandler.cancel_dump_traceback_later()
        timer.cancel()
    return left


#: after the traceback of a hung teardown, the process ends this much later (s: the dump is
#: written by then)
HANG_EXIT_AFTER_DUMP_S = 0.3

#: teardowns left for the end of the entry point (:func:`closes_contexts_last`), or None
#: when every teardown runs at once
_pending = None


def close_soon(executor, node, context, leave=()):
    """
    Close a context now, or at the end of the entry point when it asked for that.

    Under :func:`closes_contexts_last` the teardown waits until the entry point has its
    exit status (its output written) or until the next :func:`domain_context`, so that a
    teardown that hangs inside Fast DDS (:data:`TEARDOWN_HANG_S`) can end the process with
    the run's own status and cost nothing of its output.

    :param executor: rclpy executor or None.
    :param node: rclpy node or None.
    :param context: rclpy Context or None.
    :param leave: the graph's node names, for :func:`close_context`.
    :returns: what :func:`close_context` returns, or None when the teardown was left for later.
    """
    if _pending is None:
        return close_context(executor, node, context, leave=leave)
    _pending.append((executor, node, context, leave))
    return None


def close_pending(status=1, deadline_s=TEARDOWN_HANG_S, leave_wait_s=LEAVE_WAIT_S):
    """
    Close the teardowns :func:`close_soon` left, each within ``deadline_s``.

    :param status: the exit status should one of them hang.
    :param deadline_s: longest wall time of each (s).
    :param leave_wait_s: longest wait of each for its graph to leave the domain (s).
    """
    while _pending:
        executor, node, context, leave = _pending.pop(0)
        close_context(executor, node, context, deadline_s, status, leave, leave_wait_s)


def closes_contexts_last(main):
    """
    Decorate an entry point: the rclpy contexts its harnesses close are closed at its end.

    The entry point returns its exit status first (every report written); a teardown that
    then hangs ends the process with that status within :data:`TEARDOWN_HANG_S` (10 s here:
    nothing is left to wait for) and its traceback on stderr.

    :param main: ``main(argv=None)`` returning an exit status.
    :returns: the decorated entry point.
    """
    @functools.wraps(main)
    def run(*args, **kwargs):
        global _pending
        outer, _pending = _pending, []
        status = 1
        try:
            status = main(*args, **kwargs)
            return status
        finally:
            code = status if isinstance(status, int) else (0 if status is None else 1)
            try:
                # (no wait for the graph to leave: a hang costs nothing of the output now)
                close_pending(code, ENTRY_POINT_TEARDOWN_S, leave_wait_s=0.0)
            finally:
                _pending = outer
    return run


#: longest teardown at the end of an entry point (s)
ENTRY_POINT_TEARDOWN_S = 10.0

# a process forked with a live DDS participant (a pool of workers) inherits its threads'
# locks mid-use: the teardowns left for later happen before any fork
os.register_at_fork(before=close_pending)


class _Timespec(ctypes.Structure):
    _fields_ = [('sec', ctypes.c_long), ('nsec', ctypes.c_long)]


class _Itimerspec(ctypes.Structure):
    _fields_ = [('interval', _Timespec), ('value', _Timespec)]


class _Sigevent(ctypes.Structure):
    # glibc's struct sigevent with SIGEV_THREAD (64 bytes on 64-bit Linux)
    _fields_ = [('value', ctypes.c_void_p), ('signo', ctypes.c_int), ('notify', ctypes.c_int),
                ('function', ctypes.c_void_p), ('attribute', ctypes.c_void_p),
                ('pad', ctypes.c_int * 8)]


_SIGEV_THREAD, _CLOCK_MONOTONIC = 2, 1


class _ExitTimer:
    """A POSIX timer whose expiry calls ``_exit(status)`` in a thread of the C library's."""

    def __init__(self, delay_s, status):
        self._libc = ctypes.CDLL(None, use_errno=True)
        exit_fn = ctypes.cast(self._libc._exit, ctypes.c_void_p).value
        event = _Sigevent(value=int(status) & 0xFF, notify=_SIGEV_THREAD, function=exit_fn)
        self._id = ctypes.c_void_p()
        if self._libc.timer_create(_CLOCK_MONOTONIC, ctypes.byref(event),
                                   ctypes.byref(self._id)) != 0:
            raise OSError(ctypes.get_errno(), 'timer_create')
        sec = int(delay_s)
        spec = _Itimerspec(value=_Timespec(sec, int((delay_s - sec) * 1e9)))
        if self._libc.timer_settime(self._id, 0, ctypes.byref(spec), None) != 0:
            self.cancel()
            raise OSError(ctypes.get_errno(), 'timer_settime')

    def cancel(self):
        """Disarm and delete the timer (idempotent)."""
        if self._id is not None:
            self._libc.timer_delete(self._id)
            self._id = None


class _FaulthandlerExit:
    """Where POSIX timers are missing: faulthandler's own exit (status 1 only)."""

    def __init__(self, delay_s):
        faulthandler.dump_traceback_later(delay_s, exit=True)

    def cancel(self):
        """Disarm (faulthandler's one timer)."""
        faulthandler.cancel_dump_traceback_later()


def exit_later(delay_s, status):
    """
    End the process with ``status`` after ``delay_s`` unless the returned timer is cancelled.

    The exit is ``_exit`` called from a thread of the C library's (a POSIX timer with
    ``SIGEV_THREAD``): it happens whatever the process's threads hold, Python's GIL
    included (a blocked rclpy call holds it), and flushes nothing. Without POSIX timers,
    faulthandler's exit (status 1).

    :param delay_s: wall seconds.
    :param status: exit status (0-255).
    :returns: an object with ``cancel()``.
    """
    try:
        return _ExitTimer(delay_s, status)
    except (AttributeError, OSError):
        return _FaulthandlerExit(delay_s)


def refuse_busy_domain(node, domain_id, plan=None):
    """
    Raise :class:`DomainInUse` when a graph already runs in ``node``'s domain.

    Listens :func:`domain_check_s` (0: no check). With a host plan only another ``/clock``
    publisher counts (the other hosts' nodes may be up already).

    :param node: an rclpy node in the domain.
    :param domain_id: its domain (for the message).
    :param plan: a HostPlan or None.
    :raises DomainInUse: naming what runs there and a free domain.
    """
    check_s = domain_check_s()
    busy = graph_users(node, check_s) if check_s > 0.0 else []
    if plan is not None:
        busy = [b for b in busy if b.startswith('/clock publisher')]
    if busy:
        raise DomainInUse(
            'ROS domain %d already has a graph running (%s): nothing was started; '
            'use --domain-id %d (free now) or --domain-id auto'
            % (domain_id, ', '.join(busy[:6]) + (' ...' if len(busy) > 6 else ''),
               free_domain(exclude=(domain_id,))))


def publisher_endpoints(node, ros_names):
    """
    Return the publisher endpoint ids of the ROS nodes ``ros_names``, as ``node`` sees them.

    :param node: an rclpy node in the domain.
    :param ros_names: full names of the nodes (a node not in the graph has none).
    :returns: set of bytes.
    """
    out = set()
    for full in ros_names:
        ns, _, name = full.rpartition('/')
        try:
            topics = node.get_publisher_names_and_types_by_node(name, ns or '/')
        except Exception:   # the node is not (or no longer) in the graph
            continue
        for topic, _ in topics:
            out.update(bytes(i.endpoint_gid) for i in node.get_publishers_info_by_topic(topic)
                       if full_name(i.node_namespace, i.node_name) == full)
    return out


def resolve_domain(domain_id, plan=None):
    """
    Return the ROS domain a harness runs in.

    :param domain_id: an int, None (the environment's ``ROS_DOMAIN_ID``, or 0) or ``'auto'``
        (a free one, :func:`free_domain`, printed).
    :param plan: a HostPlan or None: every host of a plan must use the same domain, so
        ``'auto'`` is refused with one.
    :returns: int.
    :raises ConfigError: for ``'auto'`` with a host plan.
    """
    if domain_id == 'auto' and plan is not None:
        raise ConfigError('--domain-id auto cannot be used with a host plan (every host must '
                          'use the same domain): give a number')
    if domain_id is None:
        return int(os.environ.get('ROS_DOMAIN_ID', '0'))
    if domain_id == 'auto':
        domain_id = free_domain()
        print('ROS domain %d (free)' % domain_id, flush=True)
    return domain_id

"""
Helpers every node shares: parameter declaration with descriptors and the Jazzy main().

The ``main()`` idiom follows ros2/demos on the ``jazzy`` branch: ``rclpy.init``, spin, catch
``KeyboardInterrupt`` and ``ExternalShutdownException``, then ``destroy_node`` and
``try_shutdown``; signals stop the spin loop through a flag (see :func:`run_node`). A
configuration error found while the node is constructed is printed with the name of the
offending parameter and the process exits with status 2.
"""

import copy
import gc
import math
import os
import signal
import sys
import time

import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterException)
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from rclpy.time import Time
from rosgraph_msgs.msg import Clock as ClockMsg

from .config import ConfigError
from .names import CLOCK
from .qos import CLOCK_QOS
from .receivers import ReceiverGate

CONFIG_EXIT_CODE = 2

__all__ = ['CONFIG_EXIT_CODE', 'ConfigError', 'declare', 'declare_vector', 'declare_param',
           'declare_table', 'make_executor', 'run_node', 'subscribe_clock', 'take_tick']


def declare(node, name, default, description, lo=None, hi=None, read_only=True):
    """
    Declare a parameter with a descriptor and return its value.

    :param node: rclpy node.
    :param name: parameter name (units in the name or the description).
    :param default: default value; its type is the parameter's type.
    :param description: human description with units.
    :param lo: optional inclusive lower bound (numbers only), enforced by rclpy.
    :param hi: optional inclusive upper bound.
    :param read_only: parameters are read at start; changing them later has no effect.
    :returns: the value.
    """
    desc = ParameterDescriptor(description=description, read_only=read_only)
    if lo is not None or hi is not None:
        if isinstance(default, bool):
            raise TypeError('no range for a bool parameter')
        if isinstance(default, int):
            desc.integer_range = [IntegerRange(
                from_value=int(lo if lo is not None else -2 ** 62),
                to_value=int(hi if hi is not None else 2 ** 62), step=0)]
        else:
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(lo if lo is not None else -1e300),
                to_value=float(hi if hi is not None else 1e300), step=0.0)]
    value = node.declare_parameter(name, default, desc).value
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError('parameter %r must be finite (got %r)' % (name, value))
    return value


def declare_vector(node, name, default, description, length, positive=False):
    """
    Declare a float-array parameter and check its length and values.

    :param node: rclpy node.
    :param name: parameter name.
    :param default: default list of floats.
    :param description: description with units.
    :param length: required length.
    :param positive: require every element > 0.
    :returns: list of floats.
    :raises ConfigError: naming the parameter when the value is malformed.
    """
    value = list(declare(node, name, [float(v) for v in default], description))
    if len(value) != length:
        raise ConfigError('parameter %r must have %d elements (got %d)'
                          % (name, length, len(value)))
    if not all(math.isfinite(v) for v in value):
        raise ConfigError('parameter %r must be finite (got %r)' % (name, value))
    if positive and not all(v > 0.0 for v in value):
        raise ConfigError('parameter %r must be > 0 (got %r)' % (name, value))
    return [float(v) for v in value]


def declare_param(node, p, default=None):
    """
    Declare one table entry (:class:`quad_core.config.Param`) and return its value.

    :param node: rclpy node.
    :param p: the Param.
    :param default: default to use when ``p.default`` is None (a core's dataclass default).
    :returns: the value.
    """
    d = p.default if p.default is not None else default
    if p.length is not None:
        return declare_vector(node, p.name, d, p.description, p.length, positive=p.positive)
    return declare(node, p.name, d, p.description, lo=p.lo, hi=p.hi)


def declare_table(node, table):
    """
    Declare every parameter of a table; return name -> value.

    :param node: rclpy node.
    :param table: iterable of :class:`quad_core.config.Param`.
    :returns: dict.
    """
    return {p.name: declare_param(node, p) for p in table}


def subscribe_clock(node, callback):
    """
    Subscribe a node stepped by /clock to it, as the node's one subscription of /clock.

    rclpy's time source subscribes to /clock in every node with ``use_sim_time`` (best effort,
    depth 1); a node that steps on every tick has its own reliable subscription beside it, so
    every tick was delivered to it twice (11 of the 5-agent graph's 73 deliveries per tick).
    The time source's subscription is removed: the node's ROS clock follows the ticks it takes
    instead (:func:`take_tick`), so ``now()`` is the tick being handled. A node without
    ``use_sim_time`` keeps wall time.

    :param node: rclpy node.
    :param callback: the tick callback (rosgraph_msgs/Clock); it calls :func:`take_tick`.
    :returns: the subscription.
    """
    own = node.create_subscription(ClockMsg, CLOCK, callback, CLOCK_QOS)
    if node.get_clock().ros_time_is_active:
        for sub in list(node.subscriptions):
            if sub is not own and sub.topic_name == own.topic_name:
                node.destroy_subscription(sub)      # (the time source's)
    return own


class QuietTimer:
    """
    A steady timer that fires only once its period of wall time has passed without a poke.

    For the waits a node releases on its own (a lock-step wait that times out, an input gone
    stale): every message callback re-checks them and calls :meth:`poke`, so while messages
    come the callback is never called; once they stop it is called every period, as by the
    periodic timer it replaces. (A wake-up of rclpy's executor costs about 0.15 ms of CPU in
    an idle node; the 20 a second of each simulator and estimator and 10 of each controller
    were a third of the 16-agent graph's agents' CPU at idle, 2026-12-24.)

    A poke only sets a flag: the rcl timer ticks every half period, and the callback is
    called at the second tick in a row that found no poke since the one before, so between
    one and one and a half periods after the last poke, then every period. (Resetting the rcl
    timer at each poke cost 17-19 us of CPU and two context switches here under rclpy's
    ``EventsExecutor``, whose timers thread wakes at every reset: at 16 agents, four or five
    resets per agent and tick.)

    The period of a timer that releases a wait of ``wait_s``: an eighth of it, at most
    :data:`MAX_S` (a lock-step wait of 2 s released within 2.4 s), at least :data:`MIN_S`;
    long enough that a 16- or 32-agent graph's messages (one a period, 50-170 ms of wall time
    apart at its real-time factor) keep it from firing.

    :param node: the rclpy node.
    :param period_s: its period (wall s; :meth:`period_for` a wait).
    :param callback: called with no argument.
    """

    #: the longest and shortest period (wall s)
    MAX_S, MIN_S = 0.25, 0.01

    def __init__(self, node, period_s, callback):
        self.callback = callback
        self.poked = False
        self.quiet = 0          # ticks in a row that found no poke
        self.timer = node.create_timer(period_s / 2.0, self._tick,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))

    @classmethod
    def period_for(cls, wait_s):
        """Return the period (s) of the timer that releases a wait of ``wait_s`` (s)."""
        return min(cls.MAX_S, max(cls.MIN_S, wait_s / 8.0))

    def poke(self):
        """Start the quiet period again (a message came)."""
        self.poked = True

    def _tick(self):
        if self.poked:
            self.poked = False
            self.quiet = 0
            return
        self.quiet += 1
        if self.quiet >= 2:
            self.quiet = 0
            self.callback()


def take_tick(node, ticks, t_ns):
    """
    Return whether a node takes a /clock tick; warn (throttled) when another clock's is refused.

    A tick taken is also the node's ROS time when it runs on sim time (:func:`subscribe_clock`).

    :param node: rclpy node.
    :param ticks: its :class:`quad_core.ticks.TickFilter`.
    :param t_ns: the tick (ns).
    :returns: bool.
    """
    if ticks.take(t_ns):
        clock = node.get_clock()
        if clock.ros_time_is_active:
            clock.set_ros_time_override(Time(nanoseconds=t_ns, clock_type=ClockType.ROS_TIME))
        return True
    if ticks.was_rejected:
        node.get_logger().warn(ticks.warning(t_ns), throttle_duration_sec=1.0)
    return False


def make_executor(context=None):
    """
    Return the executor the nodes spin with.

    rclpy's C++ ``EventsExecutor`` (``rclpy.experimental``, shipped with Jazzy's rclpy 7.1)
    by default: it roughly doubled the formation graph's real-time factor here (0.37 -> 0.64
    with the clock at full speed) with identical results. ``QUAD_EXECUTOR=single`` selects the
    ``SingleThreadedExecutor``, which is also the fallback where the experimental one is absent.

    :param context: rclpy context (default: the global one).
    :returns: executor.
    """
    if os.environ.get('QUAD_EXECUTOR', 'events') == 'events':
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:
            pass
        else:
            return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def _start_profile():
    """Start a CPU-time cProfile when ``QUAD_PROFILE_DIR`` names a folder (see the README)."""
    if not os.environ.get('QUAD_PROFILE_DIR'):
        return None
    import cProfile
    import time
    profile = cProfile.Profile(time.process_time)     # CPU time: waiting costs nothing
    profile.enable()
    return profile


def _stop_profile(profile, nodes):
    """Write ``<QUAD_PROFILE_DIR>/<namespace>_<node>.prof`` (the first node names it)."""
    if profile is None:
        return
    profile.disable()
    folder = os.environ['QUAD_PROFILE_DIR']
    os.makedirs(folder, exist_ok=True)
    node = nodes[0]
    stem = (node.get_namespace().strip('/').replace('/', '_') + '_' + node.get_name()).strip('_')
    profile.dump_stats(os.path.join(folder, '%s.prof' % stem))


def _spin_all(nodes, stopped):
    """
    Spin nodes on one executor until ``stopped()``, checking it every 0.1 s.

    :param nodes: the nodes.
    :param stopped: callable; true once the process is to stop.
    """
    executor = make_executor()
    for node in nodes:
        executor.add_node(node)
    while not stopped():
        executor.spin_once(timeout_sec=0.1)


def run_node(factory, args=None, spin=None):
    """
    Run a node with the Jazzy ``main()`` idiom.

    After construction the process's objects are frozen (``gc.freeze``): the collector's
    full passes then scan only what the run allocates, and take no longer than a control
    period.

    SIGINT and SIGTERM only set a stop flag that the spin loop checks every 0.1 s, so a signal
    never interrupts rclpy's C++ code (where a KeyboardInterrupt surfaces as a RuntimeError)
    and the context stays valid while ``destroy_node`` logs its final counters. A configuration
    error (:class:`~quad_core.config.ConfigError` or rclpy's parameter exceptions) raised while
    the node is constructed is reported with its message (which names the key) and gives exit
    status :data:`CONFIG_EXIT_CODE`; any other exception shows its traceback.

    :param factory: callable returning the node, or a list of nodes that then share one
        executor (called after ``rclpy.init``).
    :param args: command-line arguments for ``rclpy.init``.
    :param spin: optional callable ``spin(node, stopped)`` replacing the default loop;
        ``stopped()`` becomes true once a signal arrived.
    :returns: process exit status.
    """
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = []

    def on_signal(signum, _frame):
        stop.append(signum)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)

    def stopped():
        return bool(stop) or not rclpy.ok()
    nodes = []
    try:
        try:
            made = factory()
        except (ConfigError, InvalidParameterValueException, InvalidParameterTypeException,
                ParameterException) as exc:
            print('[FATAL] configuration error: %s' % (exc,), file=sys.stderr, flush=True)
            return CONFIG_EXIT_CODE
        nodes = list(made) if isinstance(made, (list, tuple)) else [made]
        # what the process built so far lives to the end: out of the collector's way (a full
        # collection over it stopped every agent process for ~40 ms at about the same moment
        # of a free-running flight, the vehicles flying those periods on held commands)
        gc.collect()
        gc.freeze()
        profile = _start_profile()
        try:
            (spin or _spin_all)(nodes[0] if spin else nodes, stopped)
        finally:
            _stop_profile(profile, nodes)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


class HeldPublisher:
    """
    A publisher whose first samples wait until the nodes that read them have subscribed.

    The start protocol of the volatile data topics: until every node in ``readers`` is
    listed among the topic's subscriptions and paired with the writer (checked by
    :class:`quad_core.receivers.ReceiverGate`, which here also waits for a node that
    discovery has not found yet), each sample is kept (a copy, in order) and the check
    is repeated every ``RETRY_S`` of wall time; then the kept samples go out in order, and
    every later one at once. In lock-step the graph waits meanwhile (nothing downstream can
    step without the sample), so no reader misses a sample of the run. After ``wait_s`` the
    samples go out anyway, with a warning naming the missing readers.

    :param node: the rclpy node that publishes.
    :param publisher: its publisher.
    :param readers: full node names (empty strings ignored; none: publish at once).
    :param wait_s: longest wall wait (s; 0: publish at once).
    """

    #: wall period of the check while samples are kept (s)
    RETRY_S = 0.002

    def __init__(self, node, publisher, readers, wait_s):
        self.node = node
        self.publisher = publisher
        self.topic_name = publisher.topic_name
        self.readers = [r for r in readers if r]
        self.gate = ReceiverGate(node, publisher, wait_s, wait_absent=True)
        self.open = not self.readers or wait_s <= 0.0
        self.held = []
        self.timer = None
        self.since = None

    def publish(self, msg):
        """
        Publish ``msg`` now, or keep it until the readers have subscribed.

        :param msg: a message of the publisher's type, or its serialized bytes.
        :returns: bool, True when it went out now.
        """
        if self.open:
            self.publisher.publish(msg)
            return True
        self.held.append(msg if isinstance(msg, bytes) else copy.deepcopy(msg))
        if self.since is None:
            self.since = time.monotonic()
        return self._release()

    def _release(self):
        if self.open:
            return True
        if not self.gate.ready(self.readers):
            if self.timer is None:
                self.timer = self.node.create_timer(
                    self.RETRY_S, self._release, clock=Clock(clock_type=ClockType.STEADY_TIME))
            return False
        self.open = True
        if self.timer is not None:
            self.node.destroy_timer(self.timer)
            self.timer = None
        held, self.held = self.held, []
        for data in held:
            self.publisher.publish(data)
        self.node.get_logger().info('%s: %s subscribed, the first %d sample(s) out after '
                                    '%.3f s wall' % (self.topic_name, self.readers, len(held),
                                                     time.monotonic() - self.since))
        return True


def held_publisher(node, msg_type, topic, qos, params):
    """
    Create a publisher whose first samples wait for their readers (:class:`HeldPublisher`).

    :param node: the rclpy node.
    :param msg_type: message class.
    :param topic: topic name.
    :param qos: QoS profile.
    :param params: the node's parameter values, with ``first_sample_readers`` and
        ``first_sample_wait_s`` (:data:`quad_core.receivers.START_PARAMS`).
    :returns: HeldPublisher (its rclpy publisher is ``.publisher``).
    """
    return HeldPublisher(node, node.create_publisher(msg_type, topic, qos),
                         params['first_sample_readers'], params['first_sample_wait_s'])

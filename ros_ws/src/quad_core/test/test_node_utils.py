"""The node helpers that need a live rclpy node (in this process, in a domain of its own)."""

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from quad_core.node_utils import subscribe_clock, take_tick
from quad_core.ticks import TickFilter


def _clock_subs(node):
    return [s for s in node.subscriptions if s.topic_name == '/clock']


def test_a_node_stepped_by_the_clock_has_one_subscription_and_the_ticks_time(domain_id):
    """Its own subscription replaces the time source's; its ROS time is the tick it took."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    nodes = []
    try:
        sim = Node('stepped', context=ctx,
                   parameter_overrides=[Parameter('use_sim_time', value=True)])
        wall = Node('walled', context=ctx)
        nodes += [sim, wall]
        assert len(_clock_subs(sim)) == 1 and not _clock_subs(wall)     # the time source's
        own = subscribe_clock(sim, lambda msg: None)
        assert _clock_subs(sim) == [own]
        ticks = TickFilter(1e9)
        assert take_tick(sim, ticks, 250_000_000)
        assert sim.get_clock().now().nanoseconds == 250_000_000
        assert take_tick(sim, ticks, 260_000_000)
        assert not take_tick(sim, ticks, 100_000_000)     # (another clock's: refused)
        assert sim.get_clock().now().nanoseconds == 260_000_000
        # a node on wall time keeps it, and the one subscription it makes
        assert len(_clock_subs(wall)) == 0
        subscribe_clock(wall, lambda msg: None)
        assert len(_clock_subs(wall)) == 1
        assert take_tick(wall, TickFilter(1e9), 250_000_000)
        assert wall.get_clock().now().nanoseconds > 10 ** 18
    finally:
        for n in nodes:
            n.destroy_node()
        rclpy.try_shutdown(context=ctx)


def test_a_quiet_timer_fires_only_once_its_pokes_stop(domain_id):
    """Poked every 20 ms it never fires; left alone it fires every period from the last poke."""
    import time

    from quad_core.node_utils import QuietTimer
    assert QuietTimer.period_for(2.0) == 0.25 and QuietTimer.period_for(0.4) == 0.05
    assert QuietTimer.period_for(0.0) == QuietTimer.MIN_S
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = Node('quiet', context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    try:
        fired = []
        quiet = QuietTimer(node, 0.1, lambda: fired.append(time.monotonic()))
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            quiet.poke()
            executor.spin_once(timeout_sec=0.02)
        assert fired == []
        last = time.monotonic()
        quiet.poke()
        while time.monotonic() < last + 0.45:
            executor.spin_once(timeout_sec=0.02)
        assert 3 <= len(fired) <= 5 and fired[0] - last >= 0.09
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def test_a_tick_filter_follows_its_clocks_stamps_without_counting():
    """A rare reading after the stamps moved on is no leap; an older stamp changes nothing."""
    ticks = TickFilter(1e9)
    assert ticks.take(0)
    for t in range(1, 300):
        ticks.follow(t * 10_000_000)
    ticks.follow(5)
    assert ticks.last_ns == 2_990_000_000
    assert ticks.take(3_000_000_000) and ticks.rejected == 0 and ticks.leaps == 0

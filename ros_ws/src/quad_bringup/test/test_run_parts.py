"""
The harness's helpers that decide or measure, from facts: no graph, no ROS traffic.

When a host without the clock ends (quad_bringup.host_share.HostWatch), the progress line's
real-time factor (quad_bringup.progress.ProgressWindow), the stop order after a Ctrl-C
(GraphSpec.stop_groups), when the drain after the clock's exit has every stream's last sample
(FormationObserver.complete), and Ctrl-C / SIGTERM turned into a KeyboardInterrupt at a safe point
(quad_bringup.interrupts.StopSignals).
"""

import os
import signal
import struct
import threading

import pytest

from quad_bringup.graph import STOP_ORDER, formation_graph
from quad_bringup.host_share import HostWatch
from quad_bringup.interrupts import StopSignals
from quad_bringup.graph import NodeSpec
from quad_bringup.observers import FormationObserver
from quad_bringup.progress import ProgressWindow

pytestmark = pytest.mark.unit


def test_a_host_without_the_clock_waits_for_it_then_rides_out_a_short_absence():
    w = HostWatch(start_s=100.0, start_timeout_s=30.0, gone_s=10.0)
    assert w.update(129.0, False) is None               # not seen yet, within the start
    assert w.update(129.5, True) is None                # seen
    assert w.update(135.0, False) is None               # gone 0 s ...
    assert w.update(144.9, False) is None               # ... 9.9 s: a partition ridden out
    assert w.update(145.0, True) is None                # back: the count starts again
    assert w.update(150.0, False) is None
    assert w.update(160.0, False) is None               # 10.0 s exactly: not yet
    assert w.update(160.1, False) == 'gone'


def test_a_clock_that_never_appears_is_a_failed_start():
    w = HostWatch(start_s=0.0, start_timeout_s=30.0)
    assert w.update(30.0, False) is None
    assert w.update(30.1, False) == 'never'


def test_the_progress_rate_spans_the_last_lines_not_the_start():
    win = ProgressWindow(lines=3)
    assert win.add(10.0, 0) is None                     # nothing to measure yet
    assert win.add(11.0, 2_000_000_000) == pytest.approx(2.0)
    assert win.add(12.0, 3_000_000_000) == pytest.approx(1.5)
    # the window forgets the fast first second: (4 - 2) s of sim in 2 s of wall
    assert win.add(13.0, 4_000_000_000) == pytest.approx(1.0)


def test_after_a_ctrl_c_every_process_stops_at_once_the_clock_first():
    graph = formation_graph(None, 5.0, 0.0, bag_dir='bag')
    roles = graph.stop_groups()
    assert [graph.node(g[0]).role for g in roles][0] == STOP_ORDER[0] == 'clock'
    (once,) = graph.stop_groups(at_once=True)
    assert once[0] == 'clock'
    assert sorted(once) == sorted(n.name for n in graph.nodes)
    assert once[1:] == [n for g in roles for n in g if n != 'clock']   # otherwise role order


def test_sigterm_becomes_a_keyboard_interrupt_once_and_handlers_come_back():
    if threading.current_thread() is not threading.main_thread():
        pytest.skip('signal handlers can be set in the main thread only')
    before = signal.getsignal(signal.SIGTERM)
    s = StopSignals()
    s.install()
    try:
        s.raise_pending()                               # nothing came: nothing raised
        os.kill(os.getpid(), signal.SIGTERM)
        with pytest.raises(KeyboardInterrupt, match='signal %d' % signal.SIGTERM):
            s.raise_pending()
        s.raise_pending()                               # once
        killed = []
        s.closing(lambda: killed.append(True))
        os.kill(os.getpid(), signal.SIGTERM)            # ignored while the graph stops
        os.kill(os.getpid(), signal.SIGINT)             # a Ctrl-C kills what is left
        assert killed == [True]
    finally:
        s.restore()
    assert signal.getsignal(signal.SIGTERM) is before


def _stamped(t_ns):
    """CDR bytes that open with a std_msgs/Header stamped ``t_ns`` (what the observer reads)."""
    return b'\x00\x01\x00\x00' + struct.pack('<iI', t_ns // 10 ** 9, t_ns % 10 ** 9)


def test_the_drain_waits_for_the_last_leader_sample_and_estimate_too():
    end = 20 * 10 ** 9
    obs = FormationObserver(2, [[0.0, 0.0, 0.0]] * 2)
    streams = [obs.on_leader] + [f(i) for i in range(2) for f in (obs._odom, obs._est, obs._cmd)]
    for cb in streams:
        cb(_stamped(end - 10 ** 9))
    assert not obs.complete(end)
    for cb in streams[1:]:                       # every vehicle's state, estimate and command
        cb(_stamped(end))
    assert not obs.complete(end)                 # ... but not the leader's sample of t = 20 s
    obs.on_leader(_stamped(end))
    assert obs.complete(end)
    obs._est(1)(_stamped(end + 10 ** 7))         # an estimate ahead of the clock counts
    assert obs.complete(end)
    late = FormationObserver(1, [[0.0, 0.0, 0.0]])
    for cb in (late.on_leader, late._odom(0), late._cmd(0)):
        cb(_stamped(end))
    assert not late.complete(end)                # agent 1's estimate of t = 20 s is missing
    late.node_gone(NodeSpec('estimator1', 'quad_estimator', 'estimator_node',
                            role='estimator', agent=1))
    assert late.complete(end)                    # unless its node died
    gone = FormationObserver(1, [[0.0, 0.0, 0.0]])
    for cb in (gone._odom(0), gone._est(0), gone._cmd(0)):
        cb(_stamped(end))
    gone.node_gone(NodeSpec('leader', 'quad_topology', 'leader_node', role='leader'))
    assert gone.complete(end)

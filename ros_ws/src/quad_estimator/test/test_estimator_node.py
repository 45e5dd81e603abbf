"""The estimator node in one process: its samples in any order, one step per period."""

import math
import random

import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from quad_core import names
from quad_core.msgs import ns_to_stamp, reference_bytes, reference_from_msg
from quad_core.trajectories import RefSample
from quad_estimator.estimator_node import EstimatorNode
from quad_estimator.smc import EstimatorGains, LeaderEstimator
from quad_topology.graphs import graph_index, in_neighbours

#: two graphs of 3 agents (row i: agent i's in-neighbours, column 0 the leader), 1 s each
GRAPHS = ([[1, 0, 0, 0], [1, 1, 0, 1], [0, 1, 0, 0]],
          [[1, 0, 0, 0], [0, 1, 0, 1], [0, 0, 1, 0]])
PERIOD_NS = 10_000_000
GAINS = dict(alpha1=3.0, beta1=6.0, alpha2=2.0, beta2=0.5)


def _sample(j, t_ns):
    """Return node j's sample of ``t_ns`` as its bytes (thesis information)."""
    ts = t_ns * 1e-9
    ref = RefSample(np.array([math.sin(ts + j), 0.1 * ts * j, 1.0]),
                    np.array([math.cos(ts + j), 0.1 * j, 0.0]), np.zeros(3), np.zeros(3),
                    np.zeros(3), 0.1 * ts + j, 0.1, 0.0)
    return reference_bytes(t_ns, ref, names.WORLD_FRAME, 'thesis')


@pytest.fixture
def node():
    """Yield an estimator node of agent 2 in a context of its own (no other process)."""
    context = rclpy.Context()
    rclpy.init(context=context)
    n = EstimatorNode(context=context, parameter_overrides=[
        Parameter('agent_id', value=2), Parameter('initial_position_m', value=[2.0, -1.0, 0.0]),
        Parameter('initial_yaw_rad', value=0.7), Parameter('receiver_wait_s', value=0.0),
        Parameter('neighbour_rate_tau_s', value=0.02), Parameter('subscribe_ahead_s', value=0.9)]
        + [Parameter(k, value=v) for k, v in GAINS.items()])
    yield n
    n.destroy_node()
    rclpy.shutdown(context=context)


def test_samples_in_any_order_step_each_period_once_equal_to_the_core(node):
    """
    Whatever the order of a period's tick and samples, the node steps once, as its core.

    The core is stepped directly with the same samples (parsed as the node parses them); the
    node's estimate after 250 periods (two graph switches) equals it to the bit, and the
    node's core was stepped once per period.
    """
    node.on_graphs(String(data=names.encode_schedule(3, 1.0, GRAPHS)))
    steps = []
    step = node.core.step

    def counted(*args):
        steps.append(args[4])           # (the period's start, s)
        return step(*args)
    node.core.step = counted
    callbacks = {j: node._sample_cb(j) for j in (0, 1, 3)}
    core = LeaderEstimator([2.0, -1.0, 0.0], 0.7, EstimatorGains(**GAINS),
                           information='thesis', neighbour_rate_tau_s=0.02)
    rng = random.Random(5)
    periods = 250
    for k in range(periods):
        t = k * PERIOD_NS
        clock = Clock()
        ns_to_stamp(t, clock.clock)
        events = [('tick', None)] + [(j, _sample(j, t)) for j in (0, 1, 3)]
        if k:       # (the first tick first: the node subscribes to its neighbours at it)
            rng.shuffle(events)
        for j, data in events:
            if j == 'tick':
                node.on_clock(clock)
            elif j in node.subs:
                callbacks[j](data)
        a = GRAPHS[graph_index(t * 1e-9, 1.0, 2)]
        nbrs = in_neighbours(a, 2)
        used = [(w, reference_from_msg(_sample(j, t))[1]) for j, w in nbrs]
        core.step(PERIOD_NS * 1e-9, node.substeps, used, [j for j, _ in nbrs], t * 1e-9,
                  [t * 1e-9] * len(nbrs))
    # (the last period waits for the next tick: every period before it stepped once)
    assert steps == [k * PERIOD_NS * 1e-9 for k in range(periods)]
    assert node.t_ns == periods * PERIOD_NS
    ours, theirs = node.core.estimate(), core.estimate()
    assert ours.p.tolist() == theirs.p.tolist() and ours.v.tolist() == theirs.v.tolist()
    assert (ours.psi, ours.psi_d1) == (theirs.psi, theirs.psi_d1)


def test_samples_dropped_after_a_second_in_any_order_of_arrival():
    """
    Samples older than a second go, whether they came in stamp order or late.

    Dropping them from the front (in stamp order) or by a full scan (after one came late)
    leaves what the rule "every stamp below the cutoff goes" leaves, the newest stamp as the
    newest kept (-1 when none is), and the samples back in stamp order.
    """
    rng = random.Random(7)

    class Held:
        samples, newest, unsorted = {}, {}, set()
        _keep, _prune = EstimatorNode._keep, EstimatorNode._prune
    held = Held()
    ref = {}
    for j in (0, 1, 3):
        held.samples[j], held.newest[j], ref[j] = {}, -1, {}
    late = 0
    for k in range(3000):
        t = k * PERIOD_NS
        for j in (0, 1, 3):
            # mostly in order; now and then a late one (up to 1.5 s old), a repeat, a gap
            if rng.random() < 0.1:
                continue
            s = t if rng.random() > 0.05 else max(0, t - rng.randrange(1, 150) * PERIOD_NS)
            late += s < t
            assert held._keep(j, s, (j, s))
            ref[j][s] = (j, s)
        cutoff = t - 1_000_000_000
        held._prune(cutoff)
        for j in ref:
            ref[j] = {s: v for s, v in ref[j].items() if s >= cutoff}
            assert held.samples[j] == ref[j] and list(held.samples[j]) == sorted(ref[j])
            assert held.newest[j] == (max(ref[j]) if ref[j] else -1)
        assert not held.unsorted    # (back in stamp order after each late one)
    assert late > 300 and not held._keep(2, 0, ())

"""
Benchmark: prints a table (never asserts on time).

Rows:

* offline: RK4 physics steps per second of the simulator core alone, and closed-loop control
  steps per second of the offline lock-step runner (Chapter 2);
* node graph (clock at full speed, lock-step): odometry-to-command loop latency seen by an
  observer node (time from receiving a state to receiving the command stamped with it), p50 and
  p99, beside the same measurement through a bare rclpy relay process (Odometry in,
  WrenchStamped out, no computation, both observed by the same monitor node) in the same run;
  the real-time factor; CPU per node
  process (percent of one core over the run).
"""

import argparse
import os
import sys
import tempfile
import time

import numpy as np

import rclpy
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry

from quad_control.factory import CONTROLLERS
from quad_core import names
from quad_core.msgs import fill_odometry
from quad_core.node_utils import run_node
from quad_core.qos import COMMAND_QOS, STATE_QOS
from quad_core.state import GRAVITY, QuadState
from quad_core.trajectories import make_trajectory
from quad_offline.lockstep import controller_from_params, run_lockstep, simulator_from_params
from quad_bringup.domains import closes_contexts_last
from quad_bringup.graph import GraphSpec, NodeSpec, single_vehicle_graph
from quad_bringup.harness import Harness
from quad_bringup.observers import VehicleObserver
from quad_bringup.scenario import Scenario
from quad_bringup.single import fly_offline


def bench_offline(seconds=10.0):
    """
    Return (physics steps/s, control steps/s) of the cores.

    :param seconds: simulated seconds of each measurement.
    :returns: tuple of floats.
    """
    sim = simulator_from_params({})
    sim.set_command(sim.mass * GRAVITY, np.zeros(3), 0)            # hover
    n = int(seconds * 1000)
    t0 = time.perf_counter()
    for _ in range(n):
        sim.step()
    physics = n / (time.perf_counter() - t0)
    _, _, wall = fly_offline('chapter2', seconds)
    return physics, seconds * 100 / wall


def bench_controllers(seconds=5.0):
    """
    Return the mean wall time of one ``compute`` call per controller core (us).

    Each core flies the chapter3 scenario offline; only its ``compute`` calls are timed.

    :param seconds: simulated seconds per core.
    :returns: dict kind -> microseconds per call.
    """
    sp, cp = Scenario('chapter3').params()
    out = {}
    for kind in CONTROLLERS:
        ctrl = controller_from_params(dict(cp, controller=kind))
        spent = [0.0, 0]

        class Timed:
            def compute(self, t, state, ref):
                t0 = time.perf_counter()
                r = ctrl.compute(t, state, ref)
                spent[0] += time.perf_counter() - t0
                spent[1] += 1
                return r
        run_lockstep(simulator_from_params(sp), Timed(), make_trajectory('chapter3'), seconds,
                     100.0)
        out[kind] = spent[0] / spent[1] * 1e6
    return out


class _RelayObserver(VehicleObserver):
    """Observes the relay and feeds it: the odometry publisher lives on the harness node."""

    def attach(self, node):
        self.pub = node.create_publisher(Odometry, self.namespace + '/' + names.ODOM, STATE_QOS)
        return super().attach(node)


def bench_relay(domain_id, run_dir, n=2000):
    """
    Return the odometry-to-command latencies (ms) through a bare rclpy relay process.

    :param domain_id: ROS domain.
    :param run_dir: run folder (logs).
    :param n: messages.
    :returns: numpy array.
    """
    relay = NodeSpec('relay', 'quad_bench', 'bench_relay', use_sim_time=False)
    graph = GraphSpec('relay', [relay], 0.0, 0.0, False, [], ['/bench'])
    obs = _RelayObserver('/bench')
    with Harness(graph, run_dir, domain_id, obs, progress=False) as h:
        pub = obs.pub
        h.spin_until(lambda: False, 1.0)
        msg, state = Odometry(), QuadState()
        for k in range(1, n + 1):
            fill_odometry(msg, k * 10_000_000, state, names.WORLD_FRAME, 'b')
            pub.publish(msg)
            h.spin_until(lambda: k * 10_000_000 in obs.cmd, 1.0)
    return obs.latencies_ms()


def bench_graph(duration_s, domain_id, run_dir):
    """
    Run the Chapter 2 lock-step graph at full speed; return a dict of figures.

    :param duration_s: simulated seconds of the graph run.
    :param domain_id: ROS domain of the run.
    :param run_dir: run folder (logs).
    :returns: dict.
    """
    graph = single_vehicle_graph('chapter2', duration_s, 0.0)
    obs = VehicleObserver(graph.namespaces[0], ack=True)
    with Harness(graph, run_dir, domain_id, obs, progress=False) as h:
        run = h.run()
    return {'graph_ms': obs.latencies_ms(), 'rtf': run.real_time_factor, 'wall_s': run.wall_s,
            'cpu_pct': run.cpu_pct()}


def relay_main(args=None):
    """Entry point of ``bench_relay``: republish each Odometry as a WrenchStamped at once."""
    def factory():
        node = rclpy.create_node('bench_relay')
        pub = node.create_publisher(WrenchStamped, '/bench/cmd_wrench', COMMAND_QOS)
        cmd = WrenchStamped()

        def cb(msg):
            cmd.header.stamp = msg.header.stamp
            pub.publish(cmd)
        node.create_subscription(Odometry, '/bench/odom', cb, STATE_QOS)
        return node
    return run_node(factory, args)


@closes_contexts_last
def main(argv=None):
    """
    Entry point of ``benchmark``: print the table.

    ``--scaling``: :mod:`.scaling`; ``--free-running``: :mod:`.free_running`;
    ``--kill-stress``: :mod:`.kill_stress`; ``--engines``: :mod:`.engines`.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    if '--scaling' in argv:
        from .scaling import main as scaling_main
        return scaling_main(argv)
    if '--free-running' in argv:
        from .free_running import main as free_running_main
        return free_running_main(argv)
    if '--kill-stress' in argv:
        from .kill_stress import main as kill_stress_main
        return kill_stress_main(argv)
    if '--engines' in argv:
        from .engines import main as engines_main
        return engines_main(argv)
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--duration', type=float, default=20.0, help='graph sim seconds')
    ap.add_argument('--domain-id', type=int, default=77)
    a = ap.parse_args(argv)
    physics, control = bench_offline()
    per_call = bench_controllers()
    run_dir = tempfile.mkdtemp(prefix='quad-bench-')
    g = bench_graph(a.duration, a.domain_id, os.path.join(run_dir, 'graph'))
    g['relay_ms'] = bench_relay(a.domain_id, os.path.join(run_dir, 'relay'))
    rows = [('offline RK4 physics steps/s (simulator core)', '%.0f' % physics),
            ('offline closed-loop control steps/s (Ch.2, 1 kHz physics)', '%.0f' % control),
            ('offline real-time factor (Ch.2)', '%.1f' % (control / 100.0))]
    for kind, us in per_call.items():
        rows.append(('controller core %s: one compute() (us, chapter3 flight)' % kind,
                     '%.0f' % us))
    for name in ('relay_ms', 'graph_ms'):
        lat = g[name]
        label = ('bare rclpy relay' if name == 'relay_ms' else 'node graph odom->cmd')
        rows.append(('%s latency p50 / p99 (ms, n=%d)' % (label, len(lat)),
                     '%.3f / %.3f' % (np.percentile(lat, 50), np.percentile(lat, 99))))
    rows.append(('node graph real-time factor (clock at full speed, lock-step)',
                 '%.2f' % g['rtf']))
    for n, c in g['cpu_pct'].items():
        rows.append(('CPU %s (%% of one core)' % n, '%.1f' % c))
    width = max(len(r[0]) for r in rows)
    print('%-*s  %s' % (width, 'measure', 'value'))
    print('-' * (width + 16))
    for r in rows:
        print('%-*s  %s' % (width, r[0], r[1]))
    return 0

"""Benchmark: prints a table (never asserts on time).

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
import tempfile
import time

import numpy as np

from .procs import Process, isolated_env, node_command, ros_args, stop_all


def _cpu_seconds(pgid):
    total = 0.0
    tick = os.sysconf('SC_CLK_TCK')
    for pid in os.listdir('/proc'):
        if not pid.isdigit():
            continue
        try:
            with open('/proc/%s/stat' % pid) as f:
                fields = f.read().rsplit(')', 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid:
            total += (int(fields[11]) + int(fields[12])) / tick
    return total


def bench_offline(seconds=10.0):
    """Return (physics steps/s, control steps/s) of the cores.

    :param seconds: simulated seconds of each measurement.
    :returns: tuple of floats.
    """
    from quad_core.state import QuadState
    from quad_sim.dynamics import QuadSimulator, VehicleParams

    from .offline import run_scenario
    from .scenario import share_file
    sim = QuadSimulator(VehicleParams(), QuadState())
    sim.set_command(3.5 * 9.81, np.zeros(3), 0)
    n = int(seconds * 1000)
    t0 = time.perf_counter()
    for _ in range(n):
        sim.step()
    physics = n / (time.perf_counter() - t0)
    files = [share_file('quad_sim', 'config', 'sim.yaml'),
             share_file('quad_control', 'config', 'lqr.yaml'),
             share_file('quad_bringup', 'config', 'chapter2.yaml')]
    t0 = time.perf_counter()
    run_scenario('chapter2', seconds, files)
    control = seconds * 100 / (time.perf_counter() - t0)
    return physics, control


def bench_controllers(seconds=5.0):
    """Return the mean wall time of one ``compute`` call per controller core (us).

    Each core flies the chapter3 scenario offline; only its ``compute`` calls are timed.

    :param seconds: simulated seconds per core.
    :returns: dict kind -> microseconds per call.
    """
    from quad_control.factory import CONTROLLERS
    from quad_core.trajectories import make_trajectory

    from .offline import run_lockstep
    from .scenario import (controller_from_params, node_params, scenario_files,
                           simulator_from_params)
    files = scenario_files('chapter3')
    sp = node_params(files, 'quad_sim')
    out = {}
    for kind in CONTROLLERS:
        ctrl = controller_from_params(dict(node_params(files, 'quad_controller'),
                                           controller=kind))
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


def bench_graph(duration_s, domain_id, log_dir):
    """Run the lock-step graph and the bare relay; return a dict of figures.

    :param duration_s: simulated seconds of the graph run.
    :param domain_id: ROS domain of the run.
    :param log_dir: folder for process logs.
    :returns: dict.
    """
    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor

    from quad_core.msgs import fill_odometry
    from quad_core.qos import STATE_QOS
    from quad_core.state import QuadState

    from .flight import Monitor, start_graph
    from .scenario import scenario_files
    env = isolated_env(domain_id)
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    node = rclpy.create_node('benchmark', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    out = {}
    try:
        # 1. bare relay baseline
        relay = Process(node_command('quad_bringup', 'bench_relay',
                                     ros_args(use_sim_time=False)),
                        env, os.path.join(log_dir, 'relay.log'))
        obs = Monitor('/bench', context=ctx)
        ex.add_node(obs.node)
        pub = node.create_publisher(Odometry, '/bench/odom', STATE_QOS)
        try:
            obs.announce_when_matched(ex)
            time.sleep(1.0)
            msg, state = Odometry(), QuadState()
            for k in range(1, 2001):
                fill_odometry(msg, k * 10_000_000, state, 'world', 'b')
                pub.publish(msg)
                end = time.monotonic() + 1.0
                while k * 10_000_000 not in obs.cmd and time.monotonic() < end:
                    ex.spin_once(timeout_sec=0.01)
        finally:
            stop_all([relay])
            obs.node.destroy_node()
        out['relay_ms'] = obs.latencies_ms()
        # 2. the graph at full speed
        files = scenario_files('chapter2')
        obs = Monitor('/quad1', context=ctx)
        ex.add_node(obs.node)
        procs = start_graph('chapter2', files, duration_s, 0.0, env, log_dir)
        obs.announce_when_matched(ex)
        cpu0 = {n: _cpu_seconds(p.pid) for n, p in procs.items()}
        try:
            while not obs.odom and procs['clock'].poll() is None:
                ex.spin_once(timeout_sec=0.05)
            w0 = time.monotonic()
            cpu, last = dict(cpu0), 0.0
            while procs['clock'].poll() is None:
                ex.spin_once(timeout_sec=0.05)
                if time.monotonic() - last > 0.2:   # sample while every process is alive
                    cpu = {n: max(cpu[n], _cpu_seconds(p.pid)) for n, p in procs.items()}
                    last = time.monotonic()
            wall = time.monotonic() - w0
            cpu = {n: cpu[n] - cpu0[n] for n in procs}
            end_ns, deadline = int(round(duration_s * 1e9)), time.monotonic() + 2.0
            while end_ns not in obs.cmd and time.monotonic() < deadline:   # drain the last
                ex.spin_once(timeout_sec=0.01)
        finally:
            stop_all(procs.values())
            obs.node.destroy_node()
        out['graph_ms'] = obs.latencies_ms()
        out['rtf'] = duration_s / wall
        out['cpu_pct'] = {n: 100.0 * c / wall for n, c in cpu.items()}
        out['wall_s'] = wall
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    return out


def relay_main(args=None):
    """Entry point of ``bench_relay``: republish each Odometry as a WrenchStamped at once."""
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry

    from quad_core.node_utils import run_node
    from quad_core.qos import COMMAND_QOS, STATE_QOS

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


def main(argv=None):
    """Entry point of ``benchmark``: print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--duration', type=float, default=20.0, help='graph sim seconds')
    ap.add_argument('--domain-id', type=int, default=77)
    a = ap.parse_args(argv)
    physics, control = bench_offline()
    per_call = bench_controllers()
    g = bench_graph(a.duration, a.domain_id, tempfile.mkdtemp(prefix='quad-bench-'))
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

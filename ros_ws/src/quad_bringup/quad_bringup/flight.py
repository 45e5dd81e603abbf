"""The single-vehicle flight as a node graph: clock, simulator and controller processes.

Starts ``sim_clock``, ``sim_node`` (namespace ``/quad1``) and ``controller_node`` as separate
processes exactly as ``ros2 run`` does, with the scenario's parameter files; a monitor node in
this process records odometry and commands, prints progress (sim time, real-time factor,
position error), and after the clock has run its duration stops every process and prints the
Chapter 2 summary beside the offline lock-step run of the same configuration, compared at the
same sim times. Exit status 1 if a floor of the scenario is not met.
"""

import argparse
import json
import os
import sys
import time

import numpy as np

from quad_core.rotations import quat_yaw

from .metrics import flight_summary, format_summary, sample_at
from .procs import Process, check_alive, isolated_env, node_command, ros_args, stop_all
from .scenario import node_params, scenario_files

READY_TOPIC = '/flight_monitor/ready'

FLOORS = {'graph_error_after_20s_m': 0.02, 'offline_error_after_20s_m': 1e-3,
          'graph_vs_offline_m': 0.02}


def announce_ready(node, subs, executor, timeout_s):
    """Spin until every subscription has matched a publisher, then publish readiness.

    :param node: the rclpy node owning ``subs``.
    :param subs: subscriptions that must match.
    :param executor: executor spinning ``node``.
    :param timeout_s: longest wait in wall seconds.
    :returns: (True if all matched in time, the latched :data:`READY_TOPIC` publisher).
    """
    from std_msgs.msg import Empty

    from quad_core.qos import LATCHED_QOS
    end = time.monotonic() + timeout_s
    ok = False
    while time.monotonic() < end:
        ok = all(s.get_publisher_count() > 0 for s in subs)
        if ok:
            break
        executor.spin_once(timeout_sec=0.05)
    pub = node.create_publisher(Empty, READY_TOPIC, LATCHED_QOS)
    pub.publish(Empty())
    return ok, pub


class Monitor:
    """Records odometry and commands of one vehicle (an rclpy node inside).

    :param namespace: vehicle namespace, e.g. ``/quad1``.
    :param context: rclpy context (default: the global one).
    """

    def __init__(self, namespace, context=None):
        from geometry_msgs.msg import WrenchStamped
        from nav_msgs.msg import Odometry
        from rclpy.node import Node

        from quad_core.qos import COMMAND_QOS, STATE_QOS
        self.node = Node('flight_monitor', context=context)
        self.odom = {}
        self.cmd = {}
        self.rx_odom = {}
        self.rx_cmd = {}
        self.subs = [
            self.node.create_subscription(Odometry, namespace + '/odom', self.on_odom,
                                          STATE_QOS),
            self.node.create_subscription(WrenchStamped, namespace + '/cmd_wrench',
                                          self.on_cmd, COMMAND_QOS)]
        self.ready_pub = None

    def announce_when_matched(self, executor, timeout_s=60.0):
        """Spin until every subscription has matched a publisher, then publish readiness.

        The clock of :func:`start_graph` waits for a publisher on :data:`READY_TOPIC`, so no
        sample is lost to slow discovery.

        :param executor: executor spinning :attr:`node`.
        :param timeout_s: longest wait in wall seconds.
        :returns: True if all matched in time.
        """
        ok, self.ready_pub = announce_ready(self.node, self.subs, executor, timeout_s)
        return ok

    def on_odom(self, msg):
        """Keep the state at its stamp."""
        from quad_core.msgs import odometry_to_state
        parsed = odometry_to_state(msg)
        if parsed is not None:
            self.odom[parsed[0]] = parsed[1]
            self.rx_odom.setdefault(parsed[0], time.perf_counter())

    def on_cmd(self, msg):
        """Keep the command at its stamp."""
        from quad_core.msgs import wrench_to_command
        t_ns, f, tau = wrench_to_command(msg)
        self.cmd[t_ns] = (f, tau)
        self.rx_cmd.setdefault(t_ns, time.perf_counter())

    def latencies_ms(self):
        """Return, per stamp, the wall time from receiving the state to receiving its command.

        :returns: numpy array in ms.
        """
        keys = sorted(set(self.rx_odom) & set(self.rx_cmd))
        return np.array([self.rx_cmd[k] - self.rx_odom[k] for k in keys]) * 1e3

    def arrays(self):
        """Return (t, p, psi, thrust) over the stamps that have both state and command."""
        stamps = sorted(set(self.odom) & set(self.cmd))
        t = np.array(stamps) * 1e-9
        p = np.array([self.odom[s].p for s in stamps])
        q = np.array([self.odom[s].q for s in stamps])
        psi = quat_yaw(q)
        thrust = np.array([self.cmd[s][0] for s in stamps])
        return t, p, psi, thrust


def start_graph(scenario, files, duration_s, rtf, env, log_dir, namespace='/quad1',
                lockstep=True, wait_for_monitor=True, overrides=None, record=None):
    """Start the clock, simulator and controller processes (and a recorder).

    :param scenario: scenario name (for the log).
    :param files: parameter files.
    :param duration_s: sim duration for the clock.
    :param rtf: real-time factor (0: as fast as possible).
    :param env: process environment.
    :param log_dir: folder for per-process logs.
    :param namespace: vehicle namespace.
    :param lockstep: lock-step stepping.
    :param wait_for_monitor: the clock also waits for :data:`READY_TOPIC`.
    :param overrides: optional ``{'quad_sim': {...}, 'quad_controller': {...}}`` parameters.
    :param record: optional ``(bag_dir, topics)``: start the recorder, which joins the
        lock-step (the clock waits for its acknowledgement of every odometry stamp).
    :returns: dict name -> Process.
    """
    overrides = overrides or {}
    os.makedirs(log_dir, exist_ok=True)
    odom, cmd = namespace + '/odom', namespace + '/cmd_wrench'
    quad_id = int(namespace.strip('/').replace('quad', '') or 1)
    specs = {
        'sim': ('quad_sim', 'sim_node', ros_args(
            namespace=namespace, params_files=files,
            params=dict({'quad_id': quad_id, 'lockstep': lockstep},
                        **overrides.get('quad_sim', {})))),
        'controller': ('quad_control', 'controller_node', ros_args(
            namespace=namespace, params_files=files,
            params=dict({'body_frame_id': 'quad%d/base_link' % quad_id},
                        **overrides.get('quad_controller', {})))),
    }
    wait = [odom, cmd] + ([READY_TOPIC] if wait_for_monitor else [])
    if record:
        bag_dir, topics = record
        specs['recorder'] = ('quad_bringup', 'recorder', ros_args(params={
            'topics': list(topics), 'output_dir': bag_dir, 'ack_topics': [odom]}))
        wait.append('/recorder/ready')
    specs['clock'] = ('quad_sim', 'sim_clock', ros_args(
        params_files=files, use_sim_time=False,
        params={'duration_s': float(duration_s), 'real_time_factor': float(rtf),
                'odom_topics': [odom], 'wait_for_topics': wait,
                'ack_topics': ['/recorder/ack'] if record else [''],
                'lockstep': lockstep}))
    procs = {}
    for name, (pkg, exe, args) in specs.items():
        procs[name] = Process(node_command(pkg, exe, args), env,
                              os.path.join(log_dir, name + '.log'))
    return procs


def run_flight(scenario='chapter2', duration_s=60.0, rtf=1.0, run_dir=None, domain_id=None,
               progress=True, lockstep=True):
    """Fly the scenario as a node graph and compare it with the offline run.

    :param scenario: scenario name.
    :param duration_s: sim seconds.
    :param rtf: real-time factor for the clock (0: as fast as possible).
    :param run_dir: output folder (default ``runs/<scenario>-<time>``).
    :param domain_id: ROS_DOMAIN_ID for the graph (default: the environment's, or 0).
    :param progress: print progress lines.
    :param lockstep: lock-step stepping.
    :returns: (result dict, passed bool).
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from .offline import run_scenario
    files = scenario_files(scenario)
    run_dir = run_dir or os.path.join('runs', '%s-%s' % (scenario, time.strftime('%Y%m%d-%H%M%S')))
    os.makedirs(run_dir, exist_ok=True)
    if domain_id is None:
        domain_id = int(os.environ.get('ROS_DOMAIN_ID', '0'))
    env = isolated_env(domain_id)
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    rclpy.init()
    traj_name = node_params(files, 'quad_controller').get('trajectory', 'chapter2')
    from quad_core.trajectories import make_trajectory
    traj = make_trajectory(traj_name)
    mon = Monitor('/quad1')
    ex = SingleThreadedExecutor()
    ex.add_node(mon.node)
    procs = start_graph(scenario, files, duration_s, rtf, env, os.path.join(run_dir, 'logs'),
                        lockstep=lockstep)
    mon.announce_when_matched(ex)
    wall0 = None
    next_print = 0.0
    try:
        while procs['clock'].poll() is None:
            ex.spin_once(timeout_sec=0.05)
            check_alive(procs)
            if mon.odom:
                if wall0 is None:
                    wall0 = time.monotonic()
                t_ns = max(mon.odom)
                if progress and t_ns * 1e-9 >= next_print:
                    next_print += 5.0
                    ref = traj.sample(t_ns * 1e-9)
                    err = float(np.linalg.norm(mon.odom[t_ns].p - ref.p))
                    el = max(time.monotonic() - wall0, 1e-9)
                    print('  sim t=%6.2f s  real-time factor %.2f  position error %.3g m'
                          % (t_ns * 1e-9, t_ns * 1e-9 / el, err), flush=True)
        wall = time.monotonic() - (wall0 or time.monotonic())
        end_ns = int(round(duration_s * 1e9))
        deadline = time.monotonic() + 2.0
        while end_ns not in mon.cmd and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.01)
    finally:
        stop_all(procs.values())
        mon.node.destroy_node()
        rclpy.try_shutdown()
    clock_log = procs['clock'].log_text()
    t, p, psi, thrust = mon.arrays()
    graph = flight_summary(t, p, psi, thrust, traj)
    graph['real_time_factor'] = float(t[-1] / wall) if wall > 0 else None
    w0 = time.monotonic()
    log, _ = run_scenario(scenario, duration_s, files)
    offline_wall = time.monotonic() - w0
    offline = flight_summary(log['t'], log['p'], log['psi'], log['thrust'], traj)
    offline['real_time_factor'] = duration_s / offline_wall
    p_off = sample_at(log['t'], log['p'], t)
    diff = np.linalg.norm(p - p_off, axis=1)
    compare = {'max_graph_vs_offline_m': float(diff.max()),
               'samples_compared': int(len(t)),
               'samples_missing': int(len(log['t']) - len(t)),
               'missing_at_s': sorted(set(np.round(log['t'], 3)) - set(np.round(t, 3)))[:10]}
    settle = 'max_error_after_20s_m'
    checks = {
        'graph_error_after_20s_m': graph.get(settle),
        'offline_error_after_20s_m': offline.get(settle),
        'graph_vs_offline_m': compare['max_graph_vs_offline_m'],
    }
    passed = all(v is not None and v < FLOORS[k] for k, v in checks.items())
    passed = passed and offline['thrust_min_n'] > 0.0 and graph['thrust_min_n'] > 0.0
    result = {'scenario': scenario, 'duration_s': duration_s, 'graph': graph,
              'offline': offline, 'compare': compare, 'floors': FLOORS, 'passed': passed,
              'clock_log_tail': clock_log.strip().splitlines()[-1:]}
    with open(os.path.join(run_dir, 'metrics.json'), 'w') as f:
        json.dump(result, f, indent=2)
    return result, passed


def main(argv=None):
    """Entry point of ``flight``."""
    ap = argparse.ArgumentParser(description='Fly a scenario as a ROS 2 node graph.')
    ap.add_argument('--scenario', default='chapter2')
    ap.add_argument('--duration', type=float, default=60.0, help='sim seconds')
    ap.add_argument('--rtf', type=float, default=1.0,
                    help='real-time factor of the clock (0: as fast as possible)')
    ap.add_argument('--run-dir', default=None)
    ap.add_argument('--domain-id', type=int, default=None)
    a = ap.parse_args(argv)
    print('flight %s: %.0f s of sim time, real-time factor target %s'
          % (a.scenario, a.duration, a.rtf or 'max'), flush=True)
    result, passed = run_flight(a.scenario, a.duration, a.rtf, a.run_dir, a.domain_id)
    print(format_summary('node graph', result['graph']))
    print(format_summary('offline lock-step', result['offline']))
    print(format_summary('graph vs offline (same sim times)', result['compare']))
    print('floors %s: %s' % (json.dumps(FLOORS), 'PASS' if passed else 'FAIL'))
    return 0 if passed else 1


if __name__ == '__main__':
    sys.exit(main())

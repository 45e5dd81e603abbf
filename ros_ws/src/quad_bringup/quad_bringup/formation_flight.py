"""The main job: the Chapter 4 formation as a ROS 2 node graph, recorded and reported.

Starts, each as its own process as ``ros2 run`` does: the clock, the topology manager, the
virtual leader, and per agent a simulator, a controller (formation mode: its own estimate plus
d_i0) and an estimator, plus the recorder. Shows progress (sim time, real-time factor, worst
estimation and formation error, current graph), ends by itself after the duration, stops every
process, and leaves in the run folder the bag, ``metrics.json``, the figures and the process
logs (:mod:`quad_bringup.report` makes the report, with the offline run beside the graph's).
"""

import argparse
import json
import os
import shutil
import sys
import time

import numpy as np

from .flight import READY_TOPIC, announce_ready
from .formation import FormationConfigError, gain_warnings, load_formation
from .procs import Process, check_alive, isolated_env, node_command, ros_args, stop_all


def default_config():
    """Return the installed default formation file.

    :returns: path.
    """
    from .scenario import share_file
    return share_file('quad_topology', 'config', 'formation.yaml')


def record_topics(n):
    """Return the topics the recorder keeps for ``n`` agents.

    :param n: number of agents.
    :returns: list of str.
    """
    out = ['/leader/state', '/leader/bounds', '/topology/graphs', '/topology/current']
    for i in range(1, n + 1):
        out += ['/quad%d/%s' % (i, t)
                for t in ('odom', 'cmd_wrench', 'estimate', 'attitude_error')]
    return out


def start_formation(cfg_path, cfg, duration_s, rtf, env, run_dir, lockstep=True, record=True,
                    wait_for_monitor=True, estimator_params=None):
    """Start every process of the formation graph.

    :param cfg_path: formation YAML (given to the topology manager).
    :param cfg: the same file loaded by :func:`quad_bringup.formation.load_formation`.
    :param duration_s: sim seconds.
    :param rtf: real-time factor (0: as fast as possible).
    :param env: process environment.
    :param run_dir: run folder (logs in ``logs/``, bag in ``bag/``).
    :param lockstep: lock-step stepping.
    :param record: start the recorder.
    :param wait_for_monitor: the clock also waits for :data:`READY_TOPIC`.
    :param estimator_params: extra parameters for every estimator.
    :returns: dict name -> Process.
    """
    from .scenario import share_file
    n = cfg['n']
    logs = os.path.join(run_dir, 'logs')
    os.makedirs(logs, exist_ok=True)
    sim_yaml = share_file('quad_sim', 'config', 'sim.yaml')
    lqr_yaml = share_file('quad_control', 'config', 'lqr.yaml')
    rate = cfg['estimator_rate_hz']
    g = cfg['gains']
    specs = {}
    wait = ['/leader/state', '/topology/graphs']
    for i in range(1, n + 1):
        ns = '/quad%d' % i
        wait += [ns + '/odom', ns + '/cmd_wrench', ns + '/estimate']
        v = cfg['vehicle']
        specs['sim%d' % i] = ('quad_sim', 'sim_node', ros_args(
            namespace=ns, params_files=[sim_yaml], params={
                'quad_id': i, 'mass_kg': float(v['mass_kg']),
                'inertia_kgm2': [float(x) for x in v['inertia_kgm2']],
                'max_thrust_n': float(v['max_thrust_n']),
                'max_torque_nm': float(v['max_torque_nm']),
                'initial_position_m': [float(x) for x in cfg['p0'][i - 1]],
                'initial_yaw_rad': float(cfg['psi0'][i - 1]),
                'publish_rate_hz': rate, 'lockstep': lockstep}))
        c = {k: (float(x) if isinstance(x, (int, float)) else [float(y) for y in x])
             for k, x in cfg['controller'].items()}
        c.update({'reference_source': 'topic', 'control_rate_hz': rate,
                  'formation_offset_m': [float(x) for x in cfg['offsets'][i - 1]],
                  'body_frame_id': 'quad%d/base_link' % i, 'wait_for_reference': lockstep})
        specs['controller%d' % i] = ('quad_control', 'controller_node', ros_args(
            namespace=ns, params_files=[lqr_yaml], params=c,
            remaps={'reference': 'estimate'}))
        e = {k: float(getattr(g, k)) for k in g.__dataclass_fields__}
        e.update({'agent_id': i, 'initial_position_m': [float(x) for x in cfg['est_p0'][i - 1]],
                  'initial_yaw_rad': float(cfg['est_psi0'][i - 1]), 'rate_hz': rate,
                  'substeps_n': int(cfg['substeps']), 'lockstep': lockstep})
        e.update(estimator_params or {})
        specs['estimator%d' % i] = ('quad_estimator', 'estimator_node', ros_args(
            namespace=ns, params=e))
    specs['topology'] = ('quad_topology', 'topology_node', ros_args(
        params={'config_file': os.path.abspath(cfg_path)}))
    b = cfg['bounds']
    specs['leader'] = ('quad_topology', 'leader_node', ros_args(
        params=dict({'trajectory': cfg['leader_trajectory'], 'rate_hz': rate}, **b)))
    if record:
        specs['recorder'] = ('quad_bringup', 'recorder', ros_args(params={
            'topics': record_topics(n), 'output_dir': os.path.join(run_dir, 'bag'),
            'ack_topics': ['/quad%d/odom' % i for i in range(1, n + 1)]}))
        wait.append('/recorder/ready')
    specs['clock'] = ('quad_sim', 'sim_clock', ros_args(use_sim_time=False, params={
        'rate_hz': rate, 'real_time_factor': float(rtf), 'duration_s': float(duration_s),
        'lockstep': lockstep, 'odom_topics': ['/quad%d/odom' % i for i in range(1, n + 1)],
        'ack_topics': ['/recorder/ack'] if record else [''],
        'wait_for_topics': wait + ([READY_TOPIC] if wait_for_monitor else [])}))
    procs = {}
    for name, (pkg, exe, args) in specs.items():
        procs[name] = Process(node_command(pkg, exe, args), env,
                              os.path.join(logs, name + '.log'))
    return procs


class FormationMonitor:
    """Watches the formation for progress lines (an rclpy node inside).

    :param n: number of agents.
    :param offsets: d_i0.
    :param context: rclpy context.
    """

    def __init__(self, n, offsets, context=None):
        from nav_msgs.msg import Odometry
        from rclpy.node import Node
        from std_msgs.msg import String
        from trajectory_msgs.msg import JointTrajectory

        from quad_core.qos import ESTIMATE_QOS, LATCHED_QOS, STATE_QOS
        self.node = Node('flight_monitor', context=context)
        self.n, self.offsets = n, np.asarray(offsets)
        self.pos = [None] * n
        self.est = [None] * n
        self.leader = {}
        self.graph = None
        self.t_ns = 0
        self.subs = [self.node.create_subscription(JointTrajectory, '/leader/state',
                                                   self.on_leader, ESTIMATE_QOS)]
        for i in range(n):
            self.subs.append(self.node.create_subscription(
                Odometry, '/quad%d/odom' % (i + 1), self._odom(i), STATE_QOS))
            self.subs.append(self.node.create_subscription(
                JointTrajectory, '/quad%d/estimate' % (i + 1), self._est(i), ESTIMATE_QOS))
        self.node.create_subscription(String, '/topology/current', self.on_graph, LATCHED_QOS)

    def on_leader(self, msg):
        """Keep recent leader samples by stamp."""
        from quad_core.msgs import reference_from_msg
        parsed = reference_from_msg(msg)
        if parsed:
            self.leader[parsed[0]] = parsed[1].p
            if len(self.leader) > 500:
                del self.leader[min(self.leader)]

    def on_graph(self, msg):
        """Keep the current graph index."""
        self.graph = json.loads(msg.data)['index']

    def _odom(self, i):
        from quad_core.msgs import odometry_to_state

        def cb(msg):
            parsed = odometry_to_state(msg)
            if parsed:
                self.pos[i] = parsed
                self.t_ns = max(self.t_ns, parsed[0])
        return cb

    def _est(self, i):
        from quad_core.msgs import reference_from_msg

        def cb(msg):
            parsed = reference_from_msg(msg)
            if parsed:
                self.est[i] = (parsed[0], parsed[1].p)
        return cb

    def errors(self):
        """Return (worst estimation error, worst formation error) at the newest samples."""
        est_err, form_err = 0.0, 0.0
        for i in range(self.n):
            if self.est[i] and self.est[i][0] in self.leader:
                est_err = max(est_err, float(np.linalg.norm(self.est[i][1] -
                                                            self.leader[self.est[i][0]])))
            if self.pos[i] and self.pos[i][0] in self.leader:
                form_err = max(form_err, float(np.linalg.norm(
                    self.pos[i][1].p - self.leader[self.pos[i][0]] - self.offsets[i])))
        return est_err, form_err

    def announce_when_matched(self, executor, timeout_s=60.0):
        """Spin until every subscription matched a publisher, then publish readiness.

        :param executor: executor spinning :attr:`node`.
        :param timeout_s: longest wall wait.
        :returns: True if all matched in time.
        """
        ok, self.ready = announce_ready(self.node, self.subs, executor, timeout_s)
        return ok


def run_formation_flight(cfg_path=None, duration_s=20.0, rtf=1.0, run_dir=None,
                         domain_id=None, progress=True):
    """Fly the formation as a node graph, then report.

    :param cfg_path: formation YAML (default: the installed one).
    :param duration_s: sim seconds.
    :param rtf: real-time factor (0: as fast as possible).
    :param run_dir: output folder (default ``runs/formation-<time>``).
    :param domain_id: ROS_DOMAIN_ID (default: the environment's, or 0).
    :param progress: print progress lines.
    :returns: (metrics dict, passed bool).
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from .report import make_report
    cfg_path = cfg_path or default_config()
    cfg = load_formation(cfg_path)
    for w in gain_warnings(cfg):
        print('WARNING: ' + w, flush=True)
    run_dir = run_dir or os.path.join('runs', 'formation-' + time.strftime('%Y%m%d-%H%M%S'))
    os.makedirs(run_dir, exist_ok=True)
    shutil.copy(cfg_path, os.path.join(run_dir, 'formation.yaml'))
    if domain_id is None:
        domain_id = int(os.environ.get('ROS_DOMAIN_ID', '0'))
    env = isolated_env(domain_id)
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    mon = FormationMonitor(cfg['n'], cfg['offsets'], context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(mon.node)
    procs = start_formation(cfg_path, cfg, duration_s, rtf, env, run_dir)
    wall0, next_print = None, 0.0
    try:
        mon.announce_when_matched(ex)
        while procs['clock'].poll() is None:
            ex.spin_once(timeout_sec=0.05)
            check_alive(procs)
            if mon.t_ns and wall0 is None:
                wall0 = time.monotonic()
            t = mon.t_ns * 1e-9
            if progress and wall0 is not None and t >= next_print:
                next_print += 1.0
                e_est, e_form = mon.errors()
                el = max(time.monotonic() - wall0, 1e-9)
                print('  sim t=%6.2f s  rtf %.2f  worst estimate error %.3f m  worst formation '
                      'error %.3f m  graph %s' % (t, t / el, e_est, e_form, mon.graph),
                      flush=True)
        wall = time.monotonic() - (wall0 or time.monotonic())
        time.sleep(0.5)
    finally:
        rec = [procs[k] for k in procs if k == 'recorder']
        stop_all(rec)
        stop_all([p for k, p in procs.items() if k != 'recorder'])
        mon.node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    metrics = make_report(os.path.join(run_dir, 'bag'), run_dir, cfg)
    metrics['graph']['real_time_factor'] = duration_s / wall if wall > 0 else None
    passed = check_floors(metrics)
    metrics['passed'] = passed
    with open(os.path.join(run_dir, 'metrics.json'), 'w') as f:
        json.dump(metrics, f, indent=2)
    return metrics, passed


FLOORS = {'estimate_within_5cm_by_3s': 0.05, 'offline_formation_rms_m': 0.02,
          'graph_formation_rms_m': 0.05}


def check_floors(metrics):
    """Return whether the Chapter 4 floors hold in a report's metrics.

    :param metrics: from :func:`quad_bringup.report.make_report`.
    :returns: bool.
    """
    ok = True
    for run, rms_floor in (('graph', FLOORS['graph_formation_rms_m']),
                           ('offline', FLOORS['offline_formation_rms_m'])):
        m = metrics.get(run)
        if not m:
            ok = False
            continue
        e = m.get('max_estimate_error_after_3s_m')
        rms = m.get('formation_error_rms_10_20s_m')
        ok = ok and e is not None and e < FLOORS['estimate_within_5cm_by_3s']
        ok = ok and rms is not None and max(rms) <= rms_floor
    return ok


def main(argv=None):
    """Entry point of ``formation_flight``."""
    ap = argparse.ArgumentParser(description='Fly the Chapter 4 formation as a node graph.')
    ap.add_argument('--config', default=None, help='formation YAML')
    ap.add_argument('--duration', type=float, default=20.0, help='sim seconds')
    ap.add_argument('--rtf', type=float, default=1.0,
                    help='real-time factor of the clock (0: as fast as possible)')
    ap.add_argument('--run-dir', default=None)
    ap.add_argument('--domain-id', type=int, default=None)
    a = ap.parse_args(argv)
    print('formation flight: %.0f s of sim time, real-time factor target %s'
          % (a.duration, a.rtf or 'max'), flush=True)
    try:
        metrics, passed = run_formation_flight(a.config, a.duration, a.rtf, a.run_dir,
                                               a.domain_id)
    except FormationConfigError as exc:
        print('error: %s' % exc, file=sys.stderr)
        return 2
    from .report import format_metrics
    print(format_metrics(metrics))
    print('floors %s: %s' % (json.dumps(FLOORS), 'PASS' if passed else 'FAIL'))
    print('run folder: %s' % metrics['run_dir'])
    return 0 if passed else 1


if __name__ == '__main__':
    sys.exit(main())

"""Integration: the formation graph as real processes, in its own ROS domain (issue 3).

* a short 5-agent run in lock-step: estimates converge, the graph switches, the graph equals
  the offline run; the recorder is killed with SIGKILL mid-run, its bag still reads and the
  report tool turns it into figures;
* a non-neighbour publishing garbage on its estimate topic changes nothing;
* a bad formation file stops the topology manager with a message naming the problem.
"""

import json
import signal
import subprocess
import time

import numpy as np
import pytest
import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor

from quad_bringup.formation import load_formation, run_estimators_offline, run_formation_offline
from quad_bringup.formation_flight import FormationMonitor, default_config, start_formation
from quad_bringup.procs import Process, isolated_env, node_command, ros_args, stop_all
from quad_bringup.report import read_bag


def test_formation_graph_converges_switches_and_survives_recorder_kill(domain, tmp_path):
    dom, ctx = domain
    cfg_path = default_config()
    cfg = load_formation(cfg_path)
    mon = FormationMonitor(cfg['n'], cfg['offsets'], context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(mon.node)
    procs = start_formation(cfg_path, cfg, 8.0, 0.0, isolated_env(dom), str(tmp_path))
    history = []
    killed_at = None
    try:
        assert mon.announce_when_matched(ex)
        end = time.monotonic() + 240.0
        while procs['clock'].poll() is None and time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
            history.append((time.monotonic(), mon.t_ns))
            if killed_at is None and mon.t_ns >= 6_000_000_000:
                procs['recorder'].signal(signal.SIGKILL)
                killed_at = time.monotonic()
        assert procs['clock'].poll() == 0, procs['clock'].log_text()[-2000:]
    finally:
        stop_all(procs.values())
        mon.node.destroy_node()
    assert killed_at is not None
    # the bag still reads; it lost at most the last second before the kill
    log = read_bag(str(tmp_path / 'bag'), cfg['n'])
    before = [t for w, t in history if w <= killed_at - 1.0]
    assert log['t'][-1] >= (max(before) if before else 0) * 1e-9
    assert log['t'][-1] < 6.5
    # estimates converge, the graph switches, the graph equals the offline run
    t = log['t']
    est_err = np.linalg.norm(log['est_p'] - log['p0'][:, None, :], axis=2)
    assert est_err[t >= 3.0].max() < 0.05
    assert len(set(log['graph'])) == 2 and np.count_nonzero(np.diff(log['graph'])) >= 4
    off = run_formation_offline(cfg, float(t[-1]))
    idx = np.searchsorted(off['t'], t - 1e-9)
    assert np.abs(off['p'][idx] - log['p']).max() < 1e-9
    assert np.abs(off['est_p'][idx] - log['est_p']).max() < 1e-9
    # the report tool reads the cut bag
    r = subprocess.run(node_command('quad_bringup', 'report', use_ros2=False) +
                       [str(tmp_path / 'bag'), '--no-offline', '--out', str(tmp_path / 'rep')],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert (tmp_path / 'rep' / 'fig4_3_position_estimates.png').stat().st_size > 10000
    rep = json.loads((tmp_path / 'rep' / 'report.json').read_text())
    assert rep['graph']['max_estimate_error_after_3s_m'] < 0.05
    # each estimator subscribed only to its in-neighbours
    for i in range(1, 6):
        text = procs['estimator%d' % i].log_text()
        assert 'in-neighbours' in text and 'rejected samples 0' in text


def _three_agent_config(tmp_path):
    with open(default_config()) as f:
        doc = yaml.safe_load(f)
    doc['n'] = 3
    # agent 3 is nobody's in-neighbour in either graph
    doc['graphs'] = [[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]],
                     [[0, 0, 1, 0], [1, 0, 0, 0], [1, 0, 0, 0]]]
    for key in ('position_m', 'yaw_rad'):
        doc['initial_estimates'][key] = doc['initial_estimates'][key][:3]
    for key in ('initial_position_m', 'initial_yaw_rad', 'offsets_m'):
        doc['agents'][key] = doc['agents'][key][:3]
    p = tmp_path / 'three.yaml'
    p.write_text(yaml.safe_dump(doc))
    return str(p)


def test_non_neighbour_garbage_changes_nothing(domain, tmp_path):
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    from quad_core.msgs import reference_from_msg
    from quad_core.qos import ESTIMATE_QOS
    dom, ctx = domain
    cfg_path = _three_agent_config(tmp_path)
    cfg = load_formation(cfg_path)
    env = isolated_env(dom)
    logs = tmp_path / 'logs'
    logs.mkdir()
    g = cfg['gains']
    procs = [Process(node_command('quad_topology', 'topology_node',
                                  ros_args(params={'config_file': cfg_path})),
                     env, str(logs / 'topology.log')),
             Process(node_command('quad_topology', 'leader_node', ros_args()), env,
                     str(logs / 'leader.log'))]
    for i in (1, 2):
        params = {k: float(getattr(g, k)) for k in g.__dataclass_fields__}
        params.update({'agent_id': i, 'initial_position_m': list(map(float, cfg['est_p0'][i - 1])),
                       'initial_yaw_rad': float(cfg['est_psi0'][i - 1]),
                       'substeps_n': cfg['substeps']})
        procs.append(Process(node_command('quad_estimator', 'estimator_node', ros_args(
            namespace='/quad%d' % i, params=params)), env, str(logs / ('est%d.log' % i))))
    node = rclpy.create_node('garbage', context=ctx)
    bad = node.create_publisher(JointTrajectory, '/quad3/estimate', ESTIMATE_QOS)
    got = {1: {}, 2: {}}

    def keep(i):
        def cb(msg):
            t_ns, ref = reference_from_msg(msg)
            got[i][t_ns] = ref.p
        return cb
    subs = [node.create_subscription(JointTrajectory, '/quad%d/estimate' % i, keep(i),
                                     ESTIMATE_QOS) for i in (1, 2)]
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    end = time.monotonic() + 60.0
    while time.monotonic() < end and not all(s.get_publisher_count() for s in subs):
        ex.spin_once(timeout_sec=0.05)
    from std_msgs.msg import Empty

    from quad_core.qos import LATCHED_QOS
    node.create_publisher(Empty, '/garbage_test/ready', LATCHED_QOS).publish(Empty())
    clock_args = ros_args(use_sim_time=False, params={
        'lockstep': False, 'real_time_factor': 1.0, 'duration_s': 3.0,
        'wait_for_topics': ['/quad1/estimate', '/quad2/estimate', '/leader/state',
                            '/topology/graphs', '/garbage_test/ready']})
    procs.append(Process(node_command('quad_sim', 'sim_clock', clock_args), env,
                         str(logs / 'clock.log')))
    rng = np.random.default_rng(0)
    try:
        end = time.monotonic() + 120.0
        k = 0
        next_pub = time.monotonic()
        while time.monotonic() < end and not all(3_000_000_000 in got[i] for i in (1, 2)):
            ex.spin_once(timeout_sec=0.002)
            if time.monotonic() < next_pub:
                continue
            next_pub += 0.005                       # garbage at 200 Hz
            msg = JointTrajectory()
            msg.header.stamp.sec, msg.header.stamp.nanosec = 0, (k % 300) * 10_000_000
            msg.joint_names = ['x', 'y', 'z', 'yaw'] if k % 3 else ['a']
            pt = JointTrajectoryPoint()
            pt.positions = [float('nan'), 1e9, -1e9, 5.0] if k % 2 else \
                list(rng.normal(size=4) * 100)
            msg.points = [pt]
            bad.publish(msg)
            k += 1
        assert procs[-1].popen.wait(timeout=30) == 0
    finally:
        stop_all(procs)
        node.destroy_node()
    ref = run_estimators_offline(cfg, 3.0, agents=[1, 2])
    for i in (1, 2):
        stamps = sorted(got[i])
        assert len(stamps) >= 290
        idx = np.round(np.array(stamps) * 1e-7).astype(int)
        p = np.array([got[i][s] for s in stamps])
        assert np.abs(ref['est_p'][idx, i - 1] - p).max() < 1e-9
        assert 'in-neighbours [3]' not in procs[1 + i].log_text()
    assert k > 100


@pytest.mark.parametrize('mutate,msg', [
    (lambda d: d.pop('graphs'), "missing key 'graphs'"),
    (lambda d: d['graphs'][0].pop(), 'graph 1: adjacency must be 5 x 6'),
    (lambda d: d['graphs'][0][1].__setitem__(1, float('nan')), 'NaN'),
    (lambda d: d['graphs'][1].__setitem__(2, [0, 0, 0, 0, 0, 0]),
     r'graph 2: the leader does not reach agent(s) 3'),
])
def test_bad_formation_file_stops_topology_manager(domain, tmp_path, mutate, msg):
    dom, _ = domain
    with open(default_config()) as f:
        doc = yaml.safe_load(f)
    mutate(doc)
    p = tmp_path / 'bad.yaml'
    p.write_text(yaml.safe_dump(doc))
    r = subprocess.run(node_command('quad_topology', 'topology_node',
                                    ros_args(params={'config_file': str(p)})),
                       env=isolated_env(dom), capture_output=True, text=True, timeout=60)
    assert r.returncode == 2, r.stdout + r.stderr
    assert msg in r.stderr and 'Traceback' not in r.stderr, r.stderr

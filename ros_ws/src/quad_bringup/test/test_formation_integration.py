"""
Integration: the formation graph as real processes, in its own ROS domain.

* a short 5-agent run in lock-step: estimates converge, the graph switches, the graph equals
  the offline run; the recorder is killed with SIGKILL mid-run, its bag still reads and the
  report tool turns it into figures;
* the per-agent layout (an agent's three nodes in one process) flies the same numbers, and its
  progress monitor reads the recorder's snapshots (one per second, every agent at one stamp);
* a non-neighbour publishing garbage on its estimate topic, and a second topology manager
  publishing another run's schedule, change nothing (the schedule is rejected and counted);
* a bad formation file stops the topology manager with a message naming the problem.
"""

import json
import os
import signal
import subprocess
import time

import numpy as np
import pytest
import yaml
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from quad_analysis.formation_report import read_bag
from quad_bringup.graph import GraphSpec, NodeSpec, estimator_params, formation_graph
from quad_bringup.harness import Harness, Observer
from quad_bringup.observers import FormationObserver
from quad_bringup.procs import executable_path, isolated_env
from quad_bringup.scenario import default_formation_file, formation_config
from quad_core import names
from quad_core.msgs import reference_from_msg
from quad_core.qos import ESTIMATE_QOS, LATCHED_QOS
from quad_offline.lockstep import run_estimators, run_formation
from quad_recorder.bag import read_messages, repair_bag

pytestmark = pytest.mark.integration


def test_formation_graph_converges_switches_and_survives_recorder_kill(domain_id, tmp_path):
    """
    Slow: an 8 s formation flight of 9 processes, and the report tool on its bag.

    (The per-agent layout: the recorder is its own process in both, and half the processes
    start in half the time; the per-node layout's flights are the README's main job's, the
    faults', the three hosts'.)
    """
    graph = formation_graph(None, 8.0, 0.0, bag_dir=str(tmp_path / 'bag'), layout='per-agent')
    cfg = graph.config['cfg']
    obs = FormationObserver(cfg.n, cfg.offsets)
    killed_at = []

    def kill_recorder(h):
        if not killed_at and (obs.t_ns or 0) >= 6_000_000_000:
            h.signal('recorder', signal.SIGKILL)
            killed_at.append(time.monotonic())
    with Harness(graph, str(tmp_path), domain_id, obs, progress=False, check_domain=False) as h:
        assert h.ready
        run = h.run(timeout_s=240.0, on_spin=kill_recorder)
        assert run.clock_status == 0, h.log_text('clock')[-2000:]
    assert killed_at
    # one MCAP file, cut by the kill (no summary); the readers make it whole; it lost nothing
    # that the recorder had flushed: metadata.yaml, rewritten (atomically) after each flush,
    # counts what the file held then, and every message it counts is read back. (How much
    # came after the last flush depends on the machine: flushes are 0.5 s of wall time apart,
    # and a loaded machine delays the recorder's timer.)
    # (a kill during the metadata rewrite leaves metadata.yaml.tmp beside the whole one: the
    # repair removes it)
    meta = yaml.safe_load((tmp_path / 'bag' / 'metadata.yaml').read_text())
    flushed = {t['topic_metadata']['name']: t['message_count']
               for t in meta['rosbag2_bagfile_information']['topics_with_message_count']}
    assert sum(flushed.values()) > 0
    assert repair_bag(str(tmp_path / 'bag')) == ['bag_0.mcap']
    assert sorted(os.listdir(tmp_path / 'bag')) == ['bag_0.mcap', 'metadata.yaml']
    read = {}
    for topic, _, _ in read_messages(str(tmp_path / 'bag'), sorted(flushed)):
        read[topic] = read.get(topic, 0) + 1
    assert all(read.get(t, 0) >= c for t, c in flushed.items()), (flushed, read)
    log = read_bag(str(tmp_path / 'bag'), cfg.n)
    assert 1.0 < log['t'][-1] < 6.5
    # estimates converge, the graph switches, the graph equals the offline run
    t = log['t']
    est_err = np.linalg.norm(log['est_p'] - log['p0'][:, None, :], axis=2)
    assert est_err[t >= 3.0].max() < 0.05
    assert len(set(log['graph'])) == 2 and np.count_nonzero(np.diff(log['graph'])) >= 4
    off = run_formation(cfg, float(t[-1]))
    idx = np.searchsorted(off['t'], t - 1e-9)
    assert np.abs(off['p'][idx] - log['p']).max() < 1e-9
    assert np.abs(off['est_p'][idx] - log['est_p']).max() < 1e-9
    # the report tool reads the cut bag
    r = subprocess.run([executable_path('quad_bringup', 'report'), str(tmp_path / 'bag'),
                        '--no-offline', '--out', str(tmp_path / 'rep')],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert (tmp_path / 'rep' / 'fig4_3_position_estimates.png').stat().st_size > 10000
    rep = json.loads((tmp_path / 'rep' / 'report.json').read_text())
    assert rep['graph']['max_estimate_error_after_3s_m'] < 0.05
    # each estimator subscribed only to its in-neighbours
    for i in range(1, 6):
        text = h.log_text('agent%d' % i)
        assert 'in-neighbours' in text and 'rejected samples 0' in text


@pytest.fixture(scope='module')
def per_agent_with_markers(tmp_path_factory, module_domain_id):
    """
    Fly 3 s in the per-agent layout with the markers node, late joiners watching.

    Slow: a 3 s formation flight (10 processes), shared by the layout's test and the markers'.

    :returns: dict: graph, run, the observer's lines, the ROS nodes seen, the late joiners'
        records, the run folder.
    """
    tmp_path = tmp_path_factory.mktemp('per_agent')
    graph = formation_graph(None, 3.0, 0.0, bag_dir=str(tmp_path / 'bag'), layout='per-agent',
                            markers=True)
    cfg = graph.config['cfg']
    obs = FormationObserver(cfg.n, cfg.offsets)
    lines, nodes = [], set()
    late = {}          # topic -> [sim ns at joining, first stamp received, lost count]

    def watch(h):
        lines.append(obs.errors())
        if not nodes and (obs.t_ns or 0) > 1_000_000_000:
            nodes.update(ns.rstrip('/') + '/' + name
                         for name, ns in h.node.get_node_names_and_namespaces())
            # the clock stopped (SIGSTOP) until the late joiners have paired with their
            # publishers, so that each sees the flight go on whatever the machine's speed
            # (lock-step: the graph just waits for the next tick). The reader's count shows
            # its own side; the writer pairs with it when its participant has processed the
            # reader's announcement, which an idle graph does at once: 1 s more, stopped
            # (with one core kept busy, a flight resumed at the reader's pairing delivered
            # nothing of /quad1/odom to it)
            h.signal('clock', signal.SIGSTOP)
            subs = _join_late(h.node, late, obs.t_ns)
            paired = h.spin_until(lambda: all(s.get_publisher_count() > 0 for s in subs), 30.0)
            settle = time.monotonic() + 1.0
            h.spin_until(lambda: time.monotonic() >= settle, 2.0)
            h.signal('clock', signal.SIGCONT)
            assert paired, late
    with Harness(graph, str(tmp_path), module_domain_id, obs, progress=False,
                 check_domain=False) as h:
        assert h.ready
        run = h.run(timeout_s=180.0, on_spin=watch)
        # the snapshots of the last whole seconds may still be on their way (a loaded machine
        # delays the recorder and this observer): the monitor sees them once they come
        h.spin_until(lambda: (watch(h) or lines[-1][0] or 0) >= 3_000_000_000, 10.0)
        markers_log = h.log_text('markers')
    return {'graph': graph, 'run': run, 'lines': lines, 'nodes': nodes, 'late': late,
            'dir': tmp_path, 'markers_log': markers_log}


def test_per_agent_layout_equals_offline(per_agent_with_markers):
    """Slow: reads the shared 3 s per-agent flight, checked sample by sample."""
    f = per_agent_with_markers
    graph, run, lines, nodes, late = f['graph'], f['run'], f['lines'], f['nodes'], f['late']
    tmp_path, cfg = f['dir'], graph.config['cfg']
    assert run.clock_status == 0, run.faults
    assert set(run.cpu_s) == set(graph.names)
    # late joiners as `ros2 topic echo` makes them (the publishers' durability, reliable,
    # keep last 10) got no replay of old samples and lost nothing
    for topic, (joined, first, lost) in late.items():
        assert first is not None and first >= joined - 100_000_000, (topic, joined, first)
        assert lost == 0, topic
    # the same ROS nodes as in the per-node layout, three to a process
    for i in range(1, cfg.n + 1):
        for node in ('sim_node', 'controller_node', 'estimator_node'):
            assert '/quad%d/%s' % (i, node) in nodes, sorted(nodes)
    assert len(graph.nodes) == cfg.n + 5          # + clock, leader, topology, recorder, markers
    stamps = {t for t, _, _ in lines if t is not None}
    assert stamps and all(t % 1_000_000_000 == 0 for t in stamps)   # snapshots only
    assert max(stamps) == 3_000_000_000
    log = read_bag(str(tmp_path / 'bag'), cfg.n)
    assert log['t'][-1] == pytest.approx(3.0)
    # every node reported its health on /diagnostics once per sim second, all OK
    # (but the markers node: a viewer's helper, it reports no health)
    expected = {r for s in graph.nodes if s.name != 'markers' for r in s.ros_names()}
    for k in (1, 2):      # (the polling nodes stamp theirs a little after the whole second)
        at = {name: (level, msg) for ts, name, level, msg in log['diagnostics']
              if ts // 1_000_000_000 == k}
        assert set(at) == expected, sorted(expected ^ set(at))
        assert all(v == (0, 'ok') for v in at.values()), at
    off = run_formation(cfg, 3.0)
    idx = np.searchsorted(off['t'], log['t'] - 1e-9)
    assert np.abs(off['p'][idx] - log['p']).max() == 0.0
    assert np.abs(off['est_p'][idx] - log['est_p']).max() == 0.0


def _join_late(node, late, t_ns):
    """
    Subscribe to data topics mid-flight with the QoS ``ros2 topic echo`` picks.

    :returns: the subscriptions.
    """
    subs = []
    for topic, cls in (('/quad1/odom', Odometry), ('/quad2/cmd_wrench', WrenchStamped),
                       ('/quad3/estimate', JointTrajectory), (names.LEADER_STATE,
                                                              JointTrajectory)):
        infos = node.get_publishers_info_by_topic(topic)
        assert infos, topic
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=infos[0].qos_profile.durability)
        late[topic] = [t_ns, None, 0]

        def got(msg, topic=topic):
            if late[topic][1] is None:
                late[topic][1] = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec

        def lost(info, topic=topic):
            late[topic][2] += info.total_count_change
        subs.append(node.create_subscription(
            cls, topic, got, qos, event_callbacks=SubscriptionEventCallbacks(message_lost=lost)))
    return subs


def _fly_free_running(domain_id, run_dir, rtf, duration_s, *extra):
    r = subprocess.run([executable_path('quad_bringup', 'formation_flight'), '--no-lockstep',
                        '--duration', str(duration_s), '--rtf', str(rtf), '--run-dir',
                        str(run_dir), '--domain-id', str(domain_id)] + list(extra),
                       env=isolated_env(domain_id), capture_output=True, text=True, timeout=300)
    assert (run_dir / 'metrics.json').is_file(), r.stdout[-4000:] + r.stderr[-4000:]
    m = json.loads((run_dir / 'metrics.json').read_text())
    return r, m


def _waits_for_nobody(run_dir, m, rtf):
    """Check what free-running guarantees on any machine: paced by wall time, nobody waits."""
    assert m['graph']['lockstep'] is False and m['graph']['layout'] == 'per-agent'
    assert m['graph']['real_time_factor'] <= 1.05 * rtf      # the clock never runs ahead
    logs = run_dir / 'logs'
    clock = (logs / 'clock.log').read_text()
    assert 'lockstep False' in clock and 'late ticks 0' in clock
    for i in range(1, 6):
        text = (logs / ('agent%d.log' % i)).read_text()
        assert 'lockstep=False' in text and 'no command for' not in text


def test_free_running_flight_paces_by_wall_time_and_waits_for_nobody(domain_id, tmp_path):
    """
    At a pace this machine keeps (0.25 of real time), free-running flies to the end.

    Nobody waits, every vehicle's odometry reaches the end, the bag is whole and split as
    asked. How well the formation holds depends on the machine's speed: that is the
    free-running benchmark's (``scripts/benchmark.sh --free-running``), not a test's.

    Slow: 3 s of sim time at a quarter of real time (12 s of wall time), 9 processes, the report.
    """
    run_dir = tmp_path / 'run'
    r, m = _fly_free_running(domain_id, run_dir, 0.25, 3.0, '--max-bag-duration', '1')
    assert r.returncode in (0, 1, 3), r.stdout[-3000:] + r.stderr[-3000:]
    _waits_for_nobody(run_dir, m, 0.25)
    # a new MCAP file every second of bag time, each closed whole
    meta = yaml.safe_load((run_dir / 'bag' / 'metadata.yaml').read_text())
    files = meta['rosbag2_bagfile_information']['relative_file_paths']
    assert files[:3] == ['bag_0.mcap', 'bag_1.mcap', 'bag_2.mcap'] and len(files) <= 4, files
    assert repair_bag(str(run_dir / 'bag')) == []
    log = read_bag(str(run_dir / 'bag'), 5, partial=True)
    assert log['flown'][log['t'] >= 2.9].any(axis=0).all()
    # every simulator reported its late and flown periods (once per sim second; free-running,
    # the last report may go out after the recorder has stopped: with a core busy one
    # simulator's newest recorded report was that of 2 s)
    late = {n: v for n, v in m['load']['late_periods'].items()}
    assert len(late) == 5 and all(flown >= 100 for _, flown in late.values()), late


def test_free_running_graph_that_cannot_keep_up_says_so_as_a_fault(domain_id, tmp_path):
    """
    At 6 times real time no machine of this kind keeps up: the overload is a fault.

    (This one sustains 0.4-0.7 free-running, a machine 3 times faster about 2; at 20 times
    real time some simulators lost ticks and never flew a commanded period.)

    Still nobody waits; the simulators count the periods flown on a late command (or hold
    hover in the failsafe when no command is ever fresh), report ERROR on /diagnostics, and the
    flight lists them in ``metrics.json`` ``faults`` and the fault timeline, prints them, and
    exits 3 instead of a bare FAIL.

    Slow: a 4 s free-running flight of 9 processes, the report.
    """
    run_dir = tmp_path / 'run'
    r, m = _fly_free_running(domain_id, run_dir, 6.0, 4.0)
    assert r.returncode == 3, r.stdout[-3000:] + r.stderr[-3000:]
    _waits_for_nobody(run_dir, m, 6.0)
    # the overload is a fault of the agents' simulators, in one of two forms the machine's
    # speed picks: periods flown on late commands (cannot keep up), or, when no command is
    # ever fresh (seen once in a fresh clone's suite, 2026-12-22), only the failsafe's hover
    over = [f for f in m['faults'] if 'cannot keep up with the clock' in f['what']]
    held = [f for f in m['faults'] if 'failsafe' in f['what']]
    assert over or held, m['faults']
    assert {f['node'] for f in over + held} <= {'agent%d' % i for i in range(1, 6)}, m['faults']
    if over:
        assert m['load']['overloaded']
        assert sum(v[0] for v in m['load']['late_periods'].values()) > 0
        assert 'the graph could not keep up with its clock at real-time factor 6.0' in r.stdout
        assert 'reports ERROR on /diagnostics' in r.stdout
    else:
        assert m['load']['failsafe'], m['load']
    assert 'FAULT at t=' in r.stdout
    assert (run_dir / 'fault_timeline.png').stat().st_size > 10000


def _three_agent_config(tmp_path):
    with open(default_formation_file()) as f:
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


class _Garbage(Observer):
    """Keeps agents 1 and 2's estimates; publishes garbage as agent 3 from the harness node."""

    def __init__(self):
        self.got = {1: {}, 2: {}}

    def attach(self, node):
        self.bad = node.create_publisher(JointTrajectory, '/quad3/estimate', ESTIMATE_QOS)
        return [node.create_subscription(JointTrajectory, '/quad%d/estimate' % i,
                                         self._keep(i), ESTIMATE_QOS) for i in (1, 2)]

    def _keep(self, i):
        def cb(msg):
            t_ns, ref = reference_from_msg(msg)
            self.got[i][t_ns] = ref.p
        return cb


def test_non_neighbour_garbage_changes_nothing(domain_id, tmp_path):
    """
    Samples from a node that is not an in-neighbour never enter an estimate.

    Slow: 3 s in real time of two estimators, the leader and a garbage publisher.
    """
    cfg_path = _three_agent_config(tmp_path)
    cfg = formation_config(cfg_path)
    nodes = [NodeSpec('topology', 'quad_topology', 'topology_node', role='topology',
                      params={'config_file': cfg_path}),
             NodeSpec('leader', 'quad_topology', 'leader_node', role='leader')]
    for i in (1, 2):
        params = estimator_params(cfg, i)
        nodes.append(NodeSpec('estimator%d' % i, 'quad_estimator', 'estimator_node',
                              role='estimator', namespace='/quad%d' % i, params=params))
    # (3 s after the publishers are found: each estimator has its schedule, latched, before
    # the first tick even on a loaded machine; one that got it later would start at a later
    # tick than the offline run)
    nodes.append(NodeSpec('clock', 'quad_sim', 'sim_clock', role='clock', use_sim_time=False,
                          params={'lockstep': False, 'real_time_factor': 1.0, 'duration_s': 3.0,
                                  'start_delay_s': 3.0,
                                  'wait_for_topics': ['/quad1/estimate', '/quad2/estimate',
                                                      names.LEADER_STATE, names.TOPOLOGY_GRAPHS,
                                                      names.HARNESS_READY]}))
    graph = GraphSpec('garbage', nodes, 3.0, 1.0, False, [], [])
    obs = _Garbage()
    rng = np.random.default_rng(0)
    sent = [0, time.monotonic()]

    def garbage(h):
        if time.monotonic() < sent[1]:
            return
        sent[1] += 0.005                       # garbage at 200 Hz
        k = sent[0]
        msg = JointTrajectory()
        msg.header.stamp.sec, msg.header.stamp.nanosec = 0, (k % 300) * 10_000_000
        msg.joint_names = ['x', 'y', 'z', 'yaw'] if k % 3 else ['a']
        pt = JointTrajectoryPoint()
        pt.positions = [float('nan'), 1e9, -1e9, 5.0] if k % 2 else \
            list(rng.normal(size=4) * 100)
        msg.points = [pt]
        obs.bad.publish(msg)
        sent[0] += 1
        if k >= 100 and len(sent) == 2 and all(obs.got[i] for i in (1, 2)):
            # another run's topology manager: 5 agents, another schedule (once both
            # estimators fly theirs: before, one could take this one first)
            sent.append('other')
            other = formation_config(None)
            pub = h.node.create_publisher(String, names.TOPOLOGY_GRAPHS, LATCHED_QOS)
            pub.publish(String(data=names.encode_schedule(5, 0.5, other.graphs)))
    with Harness(graph, str(tmp_path), domain_id, obs, progress=False, check_domain=False) as h:
        run = h.run(timeout_s=120.0, on_spin=garbage)
        h.spin_until(lambda: all(3_000_000_000 in obs.got[i] for i in (1, 2)), 5.0)
        assert run.clock_status == 0
    ref = run_estimators(cfg, 3.0, agents=[1, 2])
    for i in (1, 2):
        stamps = sorted(s for s in obs.got[i] if s <= 3_000_000_000)   # an estimator steps
        assert len(stamps) >= 290                                      # one period past the end
        idx = np.round(np.array(stamps) * 1e-7).astype(int)
        p = np.array([obs.got[i][s] for s in stamps])
        err = np.abs(ref['est_p'][idx, i - 1] - p).max(axis=1)
        assert err.max() < 1e-9, (
            'estimator %d: first stamps %s, first differing at %.3f s; %s' % (
                i, stamps[:3], stamps[int(np.argmax(err > 1e-9))] * 1e-9,
                [line for line in h.log_text('estimator%d' % i).splitlines()
                 if 'first estimate' in line or 'late' in line or 'left out' in line][:5]))
        assert 'in-neighbours [3]' not in h.log_text('estimator%d' % i)
        assert 'rejected a schedule that replaces the one in force (1 so far)' in \
            h.log_text('estimator%d' % i)
    assert sent[0] > 100


@pytest.mark.parametrize('mutate,msg', [
    (lambda d: d.pop('graphs'), "missing key 'graphs'"),
    (lambda d: d['graphs'][0].pop(), 'graph 1: adjacency must be 5 x 6'),
    (lambda d: d['graphs'][0][1].__setitem__(1, float('nan')), 'NaN'),
    (lambda d: d['graphs'][1].__setitem__(2, [0, 0, 0, 0, 0, 0]),
     r'graph 2: the leader does not reach agent(s) 3'),
])
def test_bad_formation_file_stops_topology_manager(domain_id, tmp_path, mutate, msg):
    with open(default_formation_file()) as f:
        doc = yaml.safe_load(f)
    mutate(doc)
    p = tmp_path / 'bad.yaml'
    p.write_text(yaml.safe_dump(doc))
    argv = NodeSpec('topology', 'quad_topology', 'topology_node',
                    params={'config_file': str(p)}).argv()
    r = subprocess.run(argv, env=isolated_env(domain_id), capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2, r.stdout + r.stderr
    assert msg in r.stderr and 'Traceback' not in r.stderr, r.stderr


def test_markers_show_the_formation_at_10_hz_and_switch_with_the_graph(per_agent_with_markers):
    """Slow: reads the shared 3 s per-agent flight, which ran the markers node."""
    f = per_agent_with_markers
    run, cfg, tmp_path = f['run'], f['graph'].config['cfg'], f['dir']
    assert run.clock_status == 0 and run.faults == [], f['markers_log'][-2000:]
    arrays = [m for _, _, m in read_messages(str(tmp_path / 'bag'), [names.MARKERS])]
    assert 25 <= len(arrays) <= 31, len(arrays)             # 10 Hz of sim time over 3 s
    last = arrays[-1].markers
    assert last[0].action == 3                                # DELETEALL, then the scene
    counts = {}
    for m in last[1:]:
        counts[m.ns] = counts.get(m.ns, 0) + 1
        assert m.header.frame_id == 'world'
    n = cfg.n
    assert counts['vehicles'] == n and counts['estimates'] == n and counts['trails'] == n
    assert counts['leader'] == 1 and counts['formation'] == 1
    # one arrow per edge of the digraph in force, over the flight each of the schedule's
    edges = {int((np.asarray(g) > 0).sum()) for g in cfg.graphs}
    assert counts['graph'] in edges
    shown = [a for a in arrays if any(m.ns == 'graph' for m in a.markers)]
    assert len(shown) >= len(arrays) - 3
    # (an arrow needs both ends: an array made before every vehicle and the leader were known
    # has fewer, seen: 2 of 6)
    whole = [a for a in shown if sum(m.ns == 'vehicles' for m in a.markers) == n
             and any(m.ns == 'leader' for m in a.markers)]
    assert len(whole) >= len(arrays) - 4
    assert {sum(m.ns == 'graph' for m in a.markers) for a in whole} == edges
    # /tf in the bag: world -> quadN/base_link at every odometry sample, world -> leader
    tf, odom = {}, {}
    for topic, _, m in read_messages(str(tmp_path / 'bag'), [names.TF, '/quad1/odom']):
        if topic == names.TF:
            (t,) = m.transforms
            st = t.header.stamp.sec * 10 ** 9 + t.header.stamp.nanosec
            tf.setdefault(t.child_frame_id, {})[st] = t
        else:
            odom[m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec] = m
    assert set(tf) == {'quad%d/base_link' % i for i in range(1, n + 1)} | {'leader'}
    assert set(tf['quad1/base_link']) == set(odom)
    for st, m in odom.items():
        t = tf['quad1/base_link'][st]
        assert t.header.frame_id == 'world'
        assert (t.transform.translation.x, t.transform.translation.z) == (
            m.pose.pose.position.x, m.pose.pose.position.z)
        assert t.transform.rotation.w == m.pose.pose.orientation.w

"""Process layouts, the clock's start protocol and large-graph discovery."""

from xml.etree import ElementTree

import pytest

from quad_bringup.graph import clock_subscriptions, formation_graph, single_vehicle_graph
from quad_bringup.group import NODE_CLASSES, split_groups
from quad_bringup.procs import GRAPH_PARTICIPANTS_MAX, isolated_env
from quad_core.config import ConfigError

pytestmark = pytest.mark.unit


def _by_name(graph):
    return {n.name: n for n in graph.nodes}


def test_per_agent_layout_hosts_the_same_nodes_with_the_same_arguments():
    per_node = formation_graph(None, 5.0, 0.0, bag_dir='bag')
    per_agent = formation_graph(None, 5.0, 0.0, bag_dir='bag', layout='per-agent')
    n = per_node.config['cfg'].n
    nodes = _by_name(per_node)
    groups = _by_name(per_agent)
    assert len(per_node.nodes) == 3 * n + 4 and len(per_agent.nodes) == n + 4
    for i in range(1, n + 1):
        group = groups['agent%d' % i]
        assert group.executable == 'node_group' and group.role == 'agent'
        argv = group.argv(use_ros2=False)
        parsed = split_groups(argv[1:])
        assert [name for name, _ in parsed] == ['sim_node', 'controller_node', 'estimator_node']
        for (name, args), kind in zip(parsed, ('sim', 'controller', 'estimator')):
            assert args == ['--ros-args'] + nodes['%s%d' % (kind, i)].ros_args()
    # the rest of the graph is the same, and the clock expects as many /clock subscriptions
    for name in ('topology', 'leader', 'recorder'):
        assert groups[name].argv(use_ros2=False) == nodes[name].argv(use_ros2=False)
    assert (groups['clock'].params['clock_subscriptions_n']
            == nodes['clock'].params['clock_subscriptions_n'])


def test_clock_subscriptions_count_time_sources_and_ticks():
    graph = formation_graph(None, 5.0, 0.0, bag_dir='bag')
    n = graph.config['cfg'].n
    # one per node: per agent the simulator's and the estimator's own (which replace their
    # time sources') and the controller's time source; the leader, the topology manager and
    # the recorder 1 each; the clock none
    assert clock_subscriptions(graph.nodes) == 3 * n + 1 + 1 + 1
    assert graph.node('clock').params['clock_subscriptions_n'] == 3 * n + 3


def test_first_samples_wait_for_the_nodes_that_read_them_in_lock_step():
    for layout in ('per-node', 'per-agent'):
        graph = formation_graph(None, 5.0, 0.0, bag_dir='bag', layout=layout)
        members = {m.name: m.params.get('first_sample_readers')
                   for spec in graph.nodes for m in (spec.members or [spec])}
        assert members['sim3'] == ['/quad3/controller_node', '/recorder']
        assert members['controller3'] == ['/quad3/sim_node', '/recorder']
        # and an estimator's and the leader's for the estimators that take them in graph 1
        first = graph.config['cfg'].graphs[0]
        assert members['estimator3'] == ['/quad3/controller_node', '/recorder'] + [
            '/quad%d/estimator_node' % j for j in range(1, 6) if first[j - 1, 3] > 0]
        assert members['leader'] == ['/recorder'] + [
            '/quad%d/estimator_node' % j for j in range(1, 6) if first[j - 1, 0] > 0]
        assert len(members['leader']) > 1 and members['recorder'] == ['/sim_clock']
        assert members['topology'] is None and members['clock'] is None
    # without a recorder the clock reads the odometry itself, and nobody waits for a recorder
    bare = _by_name(formation_graph(None, 5.0, 0.0))
    assert bare['sim1'].params['first_sample_readers'] == ['/quad1/controller_node',
                                                           '/sim_clock']
    assert '/recorder' not in bare['leader'].params['first_sample_readers']
    one = _by_name(single_vehicle_graph(bag_dir='bag'))
    assert one['controller'].params['first_sample_readers'] == ['/quad1/sim_node', '/recorder']


def test_layout_and_group_arguments_are_checked():
    with pytest.raises(ConfigError, match='layout'):
        formation_graph(None, 5.0, 0.0, layout='one-big-process')
    with pytest.raises(ConfigError, match='unknown node'):
        split_groups(['--node', 'nonsense_node', '--ros-args'])
    with pytest.raises(ConfigError, match='start with --node'):
        split_groups(['--ros-args', '-p', 'x:=1'])
    with pytest.raises(ConfigError, match='at least one'):
        split_groups([])
    assert set(NODE_CLASSES) >= {'sim_node', 'controller_node', 'estimator_node'}


def test_every_graph_gets_udp_on_localhost_and_no_shared_memory(tmp_path):
    from quad_core.config import ConfigError
    for n in (2, 53, GRAPH_PARTICIPANTS_MAX):
        env = isolated_env(30, participants=n, profile_dir=str(tmp_path))
        assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SYSTEM_DEFAULT'   # rmw keeps the profile
        root = ElementTree.parse(env['FASTRTPS_DEFAULT_PROFILES_FILE']).getroot()
        text = ElementTree.tostring(root, encoding='unicode')
        assert '<ns0:maxInitialPeersRange>120<' in text and '127.0.0.1' in text
        assert '<ns0:useBuiltinTransports>false<' in text and '<ns0:type>UDPv4<' in text
        assert 'SHM' not in text and 'multicast' not in text.lower()
        assert 'heartbeatPeriod' in text
    with pytest.raises(ConfigError, match='at most %d' % GRAPH_PARTICIPANTS_MAX):
        isolated_env(30, participants=GRAPH_PARTICIPANTS_MAX + 1, profile_dir=str(tmp_path))


def _formation_file(n):
    """Return the default formation file grown to ``n`` agents: a chain and a star."""
    import yaml
    from quad_bringup.scenario import share_file
    doc = yaml.safe_load(open(share_file('quad_topology', 'config', 'formation.yaml')))
    chain = [[1 if j == i else 0 for j in range(n + 1)] for i in range(n)]
    star = [[1 if j == 0 else 0 for j in range(n + 1)] for i in range(n)]
    p = [[float(i % 4), float(i // 4), 1.0] for i in range(n)]
    doc.update(n=n, graphs=[chain, star],
               agents={'initial_position_m': p, 'initial_yaw_rad': [0.0] * n,
                       'offsets_m': [[0.5 * (i % 4), 0.5 * (i // 4), 0.0] for i in range(n)]},
               initial_estimates={'position_m': p, 'yaw_rad': [0.0] * n})
    return doc


def test_a_large_lock_step_graph_gets_the_waits_of_a_host_plan(tmp_path):
    """16 agents one process per node: subscribe ahead, hold longer, wait longer."""
    import yaml
    from quad_bringup.graph import LARGE_GRAPH_ESTIMATOR_PARAMS, LARGE_GRAPH_PROCESSES
    from quad_bringup.scenario import share_file
    path = tmp_path / 'f16.yaml'
    path.write_text(yaml.safe_dump(_formation_file(16)))
    big = formation_graph(str(path), 5.0, 0.0, bag_dir='bag')
    assert len(big.nodes) + 1 > LARGE_GRAPH_PROCESSES
    nodes = _by_name(big)
    for k, v in LARGE_GRAPH_ESTIMATOR_PARAMS.items():
        assert nodes['estimator16'].params[k] == v, k
    wait = LARGE_GRAPH_ESTIMATOR_PARAMS['lockstep_wait_s']
    assert nodes['sim1'].params['lockstep_wait_s'] == wait
    assert nodes['clock'].params['lockstep_wait_s'] == wait
    assert nodes['leader'].params['receiver_wait_s'] == \
        LARGE_GRAPH_ESTIMATOR_PARAMS['receiver_wait_s']
    # 16 agents per agent (21 processes), the default file and free-running: as they were
    for graph in (formation_graph(str(path), 5.0, 0.0, bag_dir='bag', layout='per-agent'),
                  formation_graph(share_file('quad_topology', 'config', 'formation.yaml'),
                                  5.0, 0.0, bag_dir='bag'),
                  formation_graph(str(path), 5.0, 1.0, lockstep=False)):
        for n in graph.nodes:
            for member in n.members or [n]:
                assert 'receiver_wait_s' not in member.params, member.name


def test_the_start_waits_grow_with_the_graph(tmp_path):
    """32 agents one process per node: the clock and the harness wait longer than 60 s."""
    import yaml
    from quad_bringup.graph import START_TIMEOUT_S, START_TIMEOUT_S_PER_PROCESS
    from quad_bringup.harness import Harness
    small = formation_graph(None, 5.0, 0.0, bag_dir='bag')
    assert small.node('clock').params['start_timeout_s'] == START_TIMEOUT_S
    path = tmp_path / 'f32.yaml'
    path.write_text(yaml.safe_dump(_formation_file(32)))
    big = formation_graph(str(path), 5.0, 0.0, bag_dir='bag')
    processes = len(big.nodes) + 1
    assert processes == 3 * 32 + 5
    want = START_TIMEOUT_S_PER_PROCESS * processes
    assert want > START_TIMEOUT_S
    assert big.node('clock').params['start_timeout_s'] == want
    h = Harness(big, str(tmp_path / 'run'), domain_id=0, check_domain=False)
    assert h.ready_timeout_s == want
    assert Harness(small, str(tmp_path / 'r2'), domain_id=0,
                   check_domain=False).ready_timeout_s == START_TIMEOUT_S


def test_every_lock_step_graph_subscribes_ahead_of_a_switch(tmp_path):
    """Lock-step estimators of any size subscribe ahead; free-running ones their own lead."""
    from quad_bringup.graph import (FREE_RUNNING_SUBSCRIBE_AHEAD_S,
                                    LOCKSTEP_SUBSCRIBE_AHEAD_S)
    assert LOCKSTEP_SUBSCRIBE_AHEAD_S > 0.0
    for layout in ('per-node', 'per-agent'):
        for lockstep, ahead in ((True, LOCKSTEP_SUBSCRIBE_AHEAD_S),
                                (False, FREE_RUNNING_SUBSCRIBE_AHEAD_S)):
            graph = formation_graph(None, 5.0, 1.0, lockstep=lockstep, layout=layout)
            ests = [m for n in graph.nodes for m in n.members or [n]
                    if m.executable == 'estimator_node']
            assert len(ests) == 5
            for e in ests:
                assert e.params['subscribe_ahead_s'] == ahead, (layout, lockstep, e.name)


def test_physics_goes_to_every_simulator_and_to_the_offline_twin(tmp_path):
    """``--physics mujoco`` (or the file's vehicle.physics): every sim_node and the twin."""
    import yaml
    from quad_bringup.scenario import share_file
    graph = formation_graph(None, 5.0, 0.0, bag_dir='bag', physics='mujoco')
    sims = [n for n in graph.nodes if n.role == 'sim']
    assert sims and all(n.params['physics'] == 'mujoco' for n in sims)
    assert graph.config['cfg'].vehicle['physics'] == 'mujoco'      # (the offline twin's)
    native = formation_graph(None, 5.0, 0.0, bag_dir='bag')
    assert all('physics' not in n.params for n in native.nodes if n.role == 'sim')
    with open(share_file('quad_topology', 'config', 'formation.yaml')) as f:
        doc = yaml.safe_load(f)
    doc['vehicle']['physics'] = 'bullet'
    path = tmp_path / 'f.yaml'
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError) as e:
        formation_graph(str(path), 5.0, 0.0, bag_dir='bag')
    assert 'vehicle.physics' in str(e.value) and str(path) in str(e.value)


def test_physics_reaches_the_single_vehicle_simulator_and_its_twin():
    """``fly_chapter2.sh`` / ``fly_chapter3.sh --physics mujoco``: the sim node and the twin."""
    from quad_bringup.cli import add_physics_argument
    from quad_bringup.scenario import Scenario
    import argparse
    assert add_physics_argument(argparse.ArgumentParser()).parse_args(
        ['--physics', 'mujoco']).physics == 'mujoco'
    scenario = Scenario('chapter2', sim={'physics': 'mujoco'})
    graph = single_vehicle_graph(scenario, 5.0, 0.0)
    sim, = [n for n in graph.nodes if n.role == 'sim']
    assert 'physics:=mujoco' in ' '.join(sim.argv(use_ros2=False))
    assert scenario.params()[0]['physics'] == 'mujoco'              # (the offline twin's)


def test_the_lock_step_clock_ticks_every_few_periods_and_free_running_every_period():
    """The clock's rate: 100 Hz / CLOCK_PERIODS_PER_TICK in lock-step, 100 Hz free-running."""
    from quad_bringup.graph import CLOCK_PERIODS_PER_TICK, LOCKSTEP_WINDOW_N, _whole_periods

    def clock_hz(**kw):
        g = formation_graph(None, 1.0, kw.pop('rtf', 0.0), **kw)
        return next(s for s in g.nodes if s.role == 'clock').params['rate_hz']
    assert CLOCK_PERIODS_PER_TICK > 1
    assert clock_hz() == 100.0 / CLOCK_PERIODS_PER_TICK
    assert clock_hz(periods_per_tick=1) == 100.0
    assert clock_hz(lockstep=False, rtf=1.0) == 100.0
    with pytest.raises(ConfigError, match='clock_periods_per_tick must be an integer >= 1'):
        formation_graph(None, 1.0, 0.0, periods_per_tick=0)
    # a tick of k periods must fall on a period's instant, and the clock ticks at >= 1 Hz
    assert _whole_periods(100.0, 5) == 5 and _whole_periods(30.0, 5) == 1
    assert _whole_periods(2.0, 5) == 1
    # the window: the clock runs at most as far ahead in sim time as with a tick per period
    g = formation_graph(None, 1.0, 0.0)
    clock = next(s for s in g.nodes if s.role == 'clock').params
    assert clock['lockstep_window_n'] == 1 + (LOCKSTEP_WINDOW_N - 1) // CLOCK_PERIODS_PER_TICK
    assert (clock['lockstep_window_n'] - 1) * CLOCK_PERIODS_PER_TICK <= LOCKSTEP_WINDOW_N - 1

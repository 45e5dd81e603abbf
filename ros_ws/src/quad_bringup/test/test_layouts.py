"""The process layouts and the clock's start protocol, from the graph description (no ROS)."""

import pytest

from quad_bringup.graph import clock_subscriptions, formation_graph
from quad_bringup.group import NODE_CLASSES, split_groups
from quad_core.config import ConfigError

pytestmark = pytest.mark.unit


def _by_name(graph):
    return {n.name: n for n in graph.nodes}


def test_per_agent_layout_hosts_the_same_nodes_with_the_same_arguments():
    per_node = formation_graph(None, 5.0, 0.0, bag_dir='bag')
    per_agent = formation_graph(None, 5.0, 0.0, bag_dir='bag', layout='per-agent')
    n = per_node.config['cfg']['n']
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
    n = graph.config['cfg']['n']
    # per agent: 3 time sources + the simulator's and estimator's own subscriptions; the
    # leader 2, the topology manager and the recorder 1 each; the clock none
    assert clock_subscriptions(graph.nodes) == 5 * n + 2 + 1 + 1
    assert graph.node('clock').params['clock_subscriptions_n'] == 5 * n + 4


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

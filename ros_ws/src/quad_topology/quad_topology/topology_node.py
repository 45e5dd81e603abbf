"""Topology manager: the switching schedule of directed graphs over the leader and n agents.

Reads ``config_file`` (YAML: ``n``, ``switching_period_s``, ``graphs``; default the package's
``config/formation.yaml``), checks at start that in every graph the leader reaches every agent
(a graph that fails stops the node with an error naming the agents cut off, unless
``allow_unreachable`` is true, which only warns), then publishes, latched (transient local):

* ``/topology/graphs`` (std_msgs/String, JSON ``{"n", "period_s", "graphs"}``): the schedule,
  graph 1, 2, 1, 2, ... each for ``switching_period_s`` of sim time;
* ``/topology/current`` (std_msgs/String, JSON ``{"index", "since_s", "adjacency"}``, index
  1-based): the active graph, republished and logged at every switch.

Each estimator switches its neighbour subscriptions at the scheduled instants of sim time, so
a switch happens at the same simulated instant for every agent however late a message arrives.
"""

import json
import os

from rclpy.node import Node
from std_msgs.msg import String

from quad_core.node_utils import ConfigError, declare, run_node
from quad_core.qos import LATCHED_QOS

from .graphs import GraphError, check_graphs, graph_index


def load_schedule(path, allow_unreachable=False):
    """Read the graph schedule of a formation file.

    :param path: YAML file.
    :param allow_unreachable: accept graphs with agents the leader does not reach.
    :returns: (n, period_s, list of arrays, problems dict).
    :raises ConfigError: naming the key or the graph and agents.
    """
    import yaml
    try:
        with open(path) as f:
            doc = yaml.safe_load(f)
    except OSError as exc:
        raise ConfigError('config_file: %s' % exc)
    for key in ('n', 'switching_period_s', 'graphs'):
        if not isinstance(doc, dict) or key not in doc:
            raise ConfigError('%s: missing key %r' % (path, key))
    n, period = doc['n'], doc['switching_period_s']
    if not isinstance(n, int) or n < 1:
        raise ConfigError("%s: 'n' must be an integer >= 1" % path)
    if not isinstance(period, (int, float)) or not period > 0:
        raise ConfigError("%s: 'switching_period_s' must be > 0" % path)
    try:
        graphs, problems = check_graphs(doc['graphs'], n, allow_unreachable)
    except GraphError as exc:
        raise ConfigError('%s: %s' % (path, exc))
    return n, float(period), graphs, problems


class TopologyNode(Node):
    """The topology manager; see the module docstring."""

    def __init__(self):
        super().__init__('topology_manager')
        default = ''
        try:
            from ament_index_python.packages import get_package_share_directory
            default = os.path.join(get_package_share_directory('quad_topology'), 'config',
                                   'formation.yaml')
        except (ImportError, LookupError):
            pass
        path = declare(self, 'config_file', default, 'formation YAML with n, graphs, period')
        allow = declare(self, 'allow_unreachable', False,
                        'accept graphs in which the leader misses agents (experiments only)')
        self.n, self.period, self.graphs, problems = load_schedule(path, allow)
        for k, cut in problems.items():
            self.get_logger().warn('graph %d: the leader does not reach agent(s) %s; '
                                   'allowed by allow_unreachable' % (k, cut))
        self.pub_graphs = self.create_publisher(String, '/topology/graphs', LATCHED_QOS)
        self.pub_current = self.create_publisher(String, '/topology/current', LATCHED_QOS)
        self.pub_graphs.publish(String(data=json.dumps({
            'n': self.n, 'period_s': self.period,
            'graphs': [g.tolist() for g in self.graphs]})))
        self.index = None
        self.create_timer(min(0.05, self.period / 4.0), self.tick)
        self.get_logger().info('%d graphs over %d agents, switching every %.3f s'
                               % (len(self.graphs), self.n, self.period))

    def tick(self):
        """Publish and log the active graph when it changes."""
        t = self.get_clock().now().nanoseconds * 1e-9
        k = graph_index(t, self.period, len(self.graphs))
        if k == self.index:
            return
        self.index = k
        since = (t // self.period) * self.period
        self.pub_current.publish(String(data=json.dumps({
            'index': k + 1, 'since_s': since, 'adjacency': self.graphs[k].tolist()})))
        self.get_logger().info('t=%.3f s: graph %d active' % (since, k + 1))


def main(args=None):
    """Entry point of ``ros2 run quad_topology topology_node``."""
    return run_node(TopologyNode, args)


if __name__ == '__main__':
    raise SystemExit(main())

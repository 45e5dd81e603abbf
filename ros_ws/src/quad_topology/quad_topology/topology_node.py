"""
Topology manager: the switching schedule of directed graphs over the leader and n agents.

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

import os

from ament_index_python.packages import get_package_share_directory
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import String

from quad_core import names
from quad_core.config import Param
from quad_core.diagnostics import Diagnostics
from quad_core.node_utils import declare_table, run_node
from quad_core.qos import LATCHED_QOS
from quad_core.ticks import TickFilter

from .formation_config import load_formation
from .graphs import graph_index


def default_config_file():
    """
    Return the installed default formation file, or '' outside an installed workspace.

    :returns: path.
    """
    try:
        return os.path.join(get_package_share_directory('quad_topology'), 'config',
                            'formation.yaml')
    except (LookupError, ValueError):
        return ''


TOPOLOGY_PARAMS = (
    Param('config_file', '', "formation YAML with n, graphs, period ('': the installed one)"),
    Param('allow_unreachable', False,
          'accept graphs in which the leader misses agents (experiments only)'),
)


class TopologyNode(Node):
    """The topology manager; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('topology_node', **kwargs)
        p = declare_table(self, TOPOLOGY_PARAMS)
        cfg = load_formation(p['config_file'] or default_config_file(), p['allow_unreachable'])
        self.n, self.period, self.graphs = cfg.n, cfg.period_s, cfg.graphs
        problems = cfg.unreachable
        for k, cut in problems.items():
            self.get_logger().warn('graph %d: the leader does not reach agent(s) %s; '
                                   'allowed by allow_unreachable' % (k, cut))
        self.pub_graphs = self.create_publisher(String, names.TOPOLOGY_GRAPHS, LATCHED_QOS)
        self.pub_current = self.create_publisher(String, names.TOPOLOGY_CURRENT, LATCHED_QOS)
        self.pub_graphs.publish(String(data=names.encode_schedule(self.n, self.period,
                                                                  self.graphs)))
        self.index = None
        self.switches = 0
        self.ros_time = TickFilter(1_000_000_000)   # not another /clock publisher's time
        self.diagnostics = Diagnostics(self, lambda: (
            {'graph': (self.index or 0) + 1, 'switches': self.switches}, []))
        # steady, reading the ROS (sim) time: a timer on the ROS clock stalled the events
        # executor when another /clock publisher made that time leap
        self.create_timer(min(0.05, self.period / 4.0), self.tick,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info('%d graphs over %d agents, switching every %.3f s'
                               % (len(self.graphs), self.n, self.period))

    def tick(self):
        """Publish and log the active graph when it changes."""
        now = self.get_clock().now().nanoseconds
        if not self.ros_time.take(now):
            return
        t = now * 1e-9
        k = graph_index(t, self.period, len(self.graphs))
        self.diagnostics.tick(now)
        if k == self.index:
            return
        self.switches += self.index is not None
        self.index = k
        since = (t // self.period) * self.period
        self.pub_current.publish(String(data=names.encode_current(k + 1, since,
                                                                  self.graphs[k])))
        self.get_logger().info('t=%.3f s: graph %d active' % (since, k + 1))


def main(args=None):
    """Entry point of ``ros2 run quad_topology topology_node``."""
    return run_node(TopologyNode, args)


if __name__ == '__main__':
    raise SystemExit(main())

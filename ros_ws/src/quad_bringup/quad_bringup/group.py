r"""
Several nodes in one process: ``ros2 run quad_bringup node_group``.

Used by the ``per-agent`` layout (:func:`quad_bringup.graph.formation_graph`): one process
hosts an agent's simulator, controller and estimator, three ROS nodes with the same names,
namespaces, parameters and topics as in the default layout, spun by one executor. Each node
gets its own ``--ros-args`` (rcl's per-node arguments, ``Node(cli_args=...)``)::

    ros2 run quad_bringup node_group \\
        --node sim_node --ros-args -r __ns:=/quad1 -p quad_id:=1 ... \\
        --node controller_node --ros-args -r __ns:=/quad1 ... \\
        --node estimator_node --ros-args -r __ns:=/quad1 ...

The names after ``--node`` are the executables of :data:`NODE_CLASSES`. One process means one
DDS participant and one Python interpreter instead of three; messages between its nodes still
go through the middleware (rclpy has no intra-process shortcut), so nothing about the
algorithm or the topics changes.
"""

import importlib
import sys

from quad_core.node_utils import CONFIG_EXIT_CODE, ConfigError, run_node

#: executable -> ``module:Class`` of the nodes a group can host
NODE_CLASSES = {
    'sim_node': 'quad_sim.sim_node:SimNode',
    'controller_node': 'quad_control.controller_node:ControllerNode',
    'estimator_node': 'quad_estimator.estimator_node:EstimatorNode',
    'leader_node': 'quad_topology.leader_node:LeaderNode',
    'topology_node': 'quad_topology.topology_node:TopologyNode',
    'bench_agent_relay': 'quad_bench.relay:AgentRelay',     # (the scaling benchmark's stand-in)
}


def split_groups(argv):
    """
    Split ``--node NAME ARGS... --node NAME ARGS...`` into ``[(NAME, ARGS), ...]``.

    :param argv: arguments after the program name.
    :returns: list of (executable name, list of str).
    :raises ConfigError: for an unknown node or arguments before the first ``--node``.
    """
    groups = []
    for a in argv:
        if a == '--node':
            groups.append([None, []])
        elif not groups:
            raise ConfigError('node_group: arguments must start with --node (got %r)' % a)
        elif groups[-1][0] is None:
            if a not in NODE_CLASSES:
                raise ConfigError('node_group: unknown node %r (one of %s)'
                                  % (a, sorted(NODE_CLASSES)))
            groups[-1][0] = a
        else:
            groups[-1][1].append(a)
    if not groups or any(g[0] is None for g in groups):
        raise ConfigError('node_group: give at least one --node NAME')
    return [tuple(g) for g in groups]


def node_class(name):
    """
    Return the node class of executable ``name``.

    :param name: a key of :data:`NODE_CLASSES`.
    :returns: class.
    """
    module, cls = NODE_CLASSES[name].split(':')
    return getattr(importlib.import_module(module), cls)


def main(args=None):
    """Entry point of ``ros2 run quad_bringup node_group``."""
    argv = sys.argv[1:] if args is None else list(args)
    try:
        groups = split_groups(argv)
    except ConfigError as exc:
        print('[FATAL] configuration error: %s' % exc, file=sys.stderr, flush=True)
        return CONFIG_EXIT_CODE

    def factory():
        return [node_class(name)(cli_args=list(node_args)) for name, node_args in groups]
    return run_node(factory, args=[])


if __name__ == '__main__':
    raise SystemExit(main())

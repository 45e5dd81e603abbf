"""
Scenario files: where they are installed, and what they give each node (no rclpy).

The node graph passes the same files to the nodes with ``--params-file``; the offline runs read
them here (:func:`quad_core.config.node_params`), so both use one configuration.
"""

import os

from ament_index_python.packages import get_package_share_directory

from quad_core.config import node_params
from quad_estimator.params import GAIN_NAMES
from quad_topology.formation_config import load_formation

SCENARIOS = ('chapter2', 'chapter3', 'formation')


def share_file(package, *parts):
    """
    Return a file installed in a package's share directory.

    :param package: package name.
    :param parts: path inside ``share/<package>``.
    :returns: absolute path.
    """
    return os.path.join(get_package_share_directory(package), *parts)


def scenario_files(name):
    """
    Return the parameter files of a single-vehicle scenario, package defaults first.

    :param name: scenario name (a YAML file in quad_bringup/config).
    :returns: list of paths.
    """
    return [share_file('quad_sim', 'config', 'sim.yaml'),
            share_file('quad_control', 'config', 'lqr.yaml'),
            share_file('quad_control', 'config', 'adaptive.yaml'),
            share_file('quad_bringup', 'config', name + '.yaml')]


def default_formation_file():
    """
    Return the installed default formation file.

    :returns: path.
    """
    return share_file('quad_topology', 'config', 'formation.yaml')


def formation_config(path=None, allow_unreachable=False):
    """
    Load a formation file, requiring every estimator gain.

    :param path: formation YAML (default: the installed one).
    :param allow_unreachable: accept graphs in which the leader misses agents.
    :returns: :class:`quad_topology.formation_config.Formation`.
    :raises quad_core.config.ConfigError: naming the file and key.
    """
    return load_formation(path or default_formation_file(), allow_unreachable, GAIN_NAMES)


def single_params(files, overrides=None):
    """
    Return the (simulator, controller) parameters that files and overrides give.

    :param files: parameter files.
    :param overrides: ``{'sim_node': {...}, 'controller_node': {...}}`` applied last.
    :returns: (dict, dict).
    """
    overrides = overrides or {}
    return (dict(node_params(files, 'sim_node'), **overrides.get('sim_node', {})),
            dict(node_params(files, 'controller_node'), **overrides.get('controller_node', {})))


__all__ = ['SCENARIOS', 'share_file', 'scenario_files', 'default_formation_file',
           'formation_config', 'single_params', 'node_params']

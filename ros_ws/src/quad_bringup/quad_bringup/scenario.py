"""
Scenario files: where they are installed, and what they give each node (no rclpy).

The node graph passes the same files to the nodes with ``--params-file``; the offline runs read
them here (:func:`quad_core.config.node_params`), so both use one configuration.
"""

import dataclasses
import os

from ament_index_python.packages import get_package_share_directory

from quad_core.config import ConfigError, node_params
from quad_estimator.params import GAIN_NAMES
from quad_topology.formation_config import load_formation

SCENARIOS = ('chapter2', 'chapter3', 'formation')
#: the scenarios of one vehicle (:class:`Scenario`)
SINGLE = ('chapter2', 'chapter3')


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


@dataclasses.dataclass(frozen=True)
class Scenario:
    """
    A single-vehicle scenario (Chapters 2 and 3) as the node graph and the offline run take it.

    The node parameters are the files' (package defaults first, the scenario's last) with the
    overrides on top, the same for both runs. ``replace`` makes a variant; :meth:`with_params`
    adds overrides to those there are.

    :ivar name: ``chapter2`` or ``chapter3`` (a parameter file in quad_bringup/config).
    :ivar files: parameter files (default: :func:`scenario_files` of the name).
    :ivar sim: ``sim_node`` parameters applied after the files.
    :ivar controller: ``controller_node`` parameters applied after the files.
    """

    name: str = 'chapter2'
    files: tuple = ()
    sim: dict = dataclasses.field(default_factory=dict)
    controller: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        if self.name not in SINGLE:
            raise ConfigError('scenario must be one of %s (got %r)' % (SINGLE, self.name))
        object.__setattr__(self, 'files', tuple(self.files or scenario_files(self.name)))
        object.__setattr__(self, 'sim', dict(self.sim))
        object.__setattr__(self, 'controller', dict(self.controller))

    @classmethod
    def of(cls, scenario):
        """
        Return a scenario as given, or the named one with its own files.

        :param scenario: a :class:`Scenario` or a name.
        :returns: :class:`Scenario`.
        """
        return scenario if isinstance(scenario, cls) else cls(scenario)

    def with_params(self, sim=None, controller=None):
        """
        Return this scenario with more parameter overrides (they win over its own).

        :param sim: ``sim_node`` parameters.
        :param controller: ``controller_node`` parameters.
        :returns: :class:`Scenario`.
        """
        return dataclasses.replace(self, sim=dict(self.sim, **(sim or {})),
                                   controller=dict(self.controller, **(controller or {})))

    def params(self):
        """
        Return the parameters of the simulator and the controller.

        :returns: (dict, dict).
        """
        return (dict(node_params(self.files, 'sim_node'), **self.sim),
                dict(node_params(self.files, 'controller_node'), **self.controller))


__all__ = ['SCENARIOS', 'SINGLE', 'Scenario', 'share_file', 'scenario_files',
           'default_formation_file', 'formation_config', 'node_params']

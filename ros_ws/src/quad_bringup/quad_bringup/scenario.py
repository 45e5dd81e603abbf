"""Scenario files: ROS parameter YAML read without ROS, and cores built from it.

The node graph passes the same files to the nodes with ``--params-file``; the offline runner
reads them here, so both runs use one configuration.
"""

import os

import yaml

from quad_core.rotations import yaw_quat
from quad_core.state import QuadState


def share_file(package, *parts):
    """Return a file installed in a package's share directory.

    :param package: package name.
    :param parts: path inside ``share/<package>``.
    :returns: absolute path.
    """
    from ament_index_python.packages import get_package_share_directory
    return os.path.join(get_package_share_directory(package), *parts)


def _flatten(d, prefix=''):
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flatten(v, prefix + k + '.'))
        else:
            out[prefix + k] = v
    return out


def node_params(files, node_name):
    """Merge the parameters that ``files`` give a node, later files winning.

    Sections named ``/**``, ``/**/<node_name>`` or ``<node_name>`` apply.

    :param files: YAML parameter files.
    :param node_name: node name.
    :returns: flat dict (nested keys joined with dots, as ROS does).
    """
    out = {}
    for path in files:
        with open(path) as f:
            doc = yaml.safe_load(f) or {}
        for key, section in doc.items():
            if key.strip('/').split('/')[-1] in ('**', node_name) and 'ros__parameters' in \
                    section:
                out.update(_flatten(section['ros__parameters']))
    return out


def simulator_from_params(p):
    """Build a :class:`quad_sim.dynamics.QuadSimulator` from sim_node parameters.

    :param p: dict of parameters (defaults of the node apply for missing keys).
    :returns: QuadSimulator.
    """
    from quad_sim.dynamics import FailsafeParams, QuadSimulator, VehicleParams
    vehicle = VehicleParams(p.get('mass_kg', 3.5), tuple(p.get('inertia_kgm2', (0.13,) * 3)),
                            p.get('max_thrust_n', 200.0), p.get('max_torque_nm', 20.0))
    fs = FailsafeParams(p.get('command_timeout_s', 0.5), p.get('motor_cutoff_s', 3.0),
                        p.get('failsafe_rate_damping', 5.0))
    init = QuadState(p=list(p.get('initial_position_m', [0.0, 0.0, 0.0])),
                     v=list(p.get('initial_velocity_mps', [0.0, 0.0, 0.0])),
                     q=yaw_quat(p.get('initial_yaw_rad', 0.0)))
    return QuadSimulator(vehicle, init, p.get('physics_rate_hz', 1000.0),
                         p.get('d1_bound_mps2', 0.0), p.get('d2_bound_nm', 0.0),
                         p.get('disturbance_seed', 0), fs)


def controller_from_params(p):
    """Build the controller core named by the ``controller`` parameter.

    :param p: dict of controller_node parameters (flat, dotted keys).
    :returns: a :class:`quad_control.base.Controller`.
    """
    from quad_control.factory import build_from_dict
    return build_from_dict(p)


def scenario_files(name):
    """Return the parameter files of a scenario, package defaults first.

    :param name: scenario name (a YAML file in quad_bringup/config).
    :returns: list of paths.
    """
    return [share_file('quad_sim', 'config', 'sim.yaml'),
            share_file('quad_control', 'config', 'lqr.yaml'),
            share_file('quad_control', 'config', 'adaptive.yaml'),
            share_file('quad_bringup', 'config', name + '.yaml')]

"""
Vehicle files: the one home of every vehicle's numbers (no ROS).

One YAML file per vehicle in ``quad_core/vehicles/`` (installed with the package, also under
``share/quad_core/vehicles``), selected by name (``vehicle: thesis_ch3``) or by the path of a
file of the same form: mass, inertia, rotor limits, geometry and the sources they come from.

* ``thesis_ch2``: the Chapter 2 vehicle (3.5 kg), the simulator's and the LQR's default;
* ``thesis_ch3``: the Chapter 3 vehicle (0.85 kg), flown by Chapter 3 and the formation;
* ``crazyflie2``: Bitcraze Crazyflie 2 (27 g);
* ``iris``: the 3DR Iris of PX4's Gazebo SITL (1.5 kg class).

The simulator and the controller take a vehicle's numbers as the defaults of their own
parameters (``mass_kg``, ``inertia_kgm2``, ``max_thrust_n``, ``max_torque_nm``): a parameter
given explicitly still wins.
"""

import math
import os

import yaml

from .config import ConfigError

#: the folder of the shipped vehicle files
VEHICLE_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'vehicles')
#: the default vehicle (the simulator's and the controller's defaults)
DEFAULT_VEHICLE = 'thesis_ch2'
#: the numbers of a vehicle file: name -> (what it is, length or None for a number); the
#: geometry (:data:`OPTIONAL`) may be null: a point mass
NUMBERS = {
    'mass_kg': ('mass (kg)', None),
    'inertia_kgm2': ('diagonal inertia (kg m^2)', 3),
    'max_thrust_n': ('largest rotor thrust (N)', None),
    'max_torque_nm': ('largest body torque per axis (N m)', None),
    'arm_length_m': ('centre to rotor axis (m)', None),
    'collision_radius_m': ('radius of the sphere that holds the vehicle, rotors included (m)',
                           None),
}
#: the numbers a vehicle file may leave null (the thesis's vehicles have no geometry)
OPTIONAL = ('arm_length_m', 'collision_radius_m')
#: the keys that are text
TEXT = ('name', 'description', 'sources')
#: the numbers the simulator's parameters take from a vehicle
SIM_KEYS = ('mass_kg', 'inertia_kgm2', 'max_thrust_n', 'max_torque_nm')
#: the numbers the controller's nominal model takes from a vehicle
CONTROLLER_KEYS = ('mass_kg', 'inertia_kgm2')

_CACHE = {}


def vehicle_names():
    """Return the names of the shipped vehicles, sorted."""
    return sorted(f[:-5] for f in os.listdir(VEHICLE_DIR) if f.endswith('.yaml'))


def vehicle_path(name):
    """
    Return the file of a vehicle name (or the path itself when it names a YAML file).

    :param name: a shipped vehicle's name, or a path ending in ``.yaml``.
    :returns: str.
    :raises ConfigError: for an unknown name.
    """
    if name.endswith(('.yaml', '.yml')):
        return name
    path = os.path.join(VEHICLE_DIR, name + '.yaml')
    if not os.path.exists(path):
        raise ConfigError('vehicle %r: no such vehicle (known: %s, or the path of a vehicle '
                          'file)' % (name, ', '.join(vehicle_names())))
    return path


def load_vehicle(name=DEFAULT_VEHICLE):
    """
    Read and check one vehicle file.

    :param name: a shipped vehicle's name or a file's path.
    :returns: dict: every key of :data:`NUMBERS` (floats, or None for a geometry left null;
        the inertia a tuple) and of :data:`TEXT`.
    :raises ConfigError: naming the file and the key.
    """
    path = vehicle_path(name)
    if path in _CACHE:
        return dict(_CACHE[path])
    try:
        with open(path) as f:
            doc = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError('vehicle file %s: %s' % (path, exc))
    if not isinstance(doc, dict):
        raise ConfigError('vehicle file %s: a mapping expected' % path)
    unknown = sorted(set(doc) - set(NUMBERS) - set(TEXT))
    if unknown:
        raise ConfigError('vehicle file %s: unknown key %r (known: %s)'
                          % (path, unknown[0], ', '.join(list(NUMBERS) + list(TEXT))))
    out = {'name': str(doc.get('name') or os.path.basename(path)[:-5]),
           'description': str(doc.get('description') or ''),
           'sources': doc.get('sources') or []}
    for key, (what, length) in NUMBERS.items():
        if key not in doc:
            raise ConfigError('vehicle file %s: missing %r (%s)' % (path, key, what))
        v = doc[key]
        if v is None and key in OPTIONAL:
            out[key] = None
            continue
        values = v if length else [v]
        if (length and (not isinstance(v, list) or len(v) != length)) or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
                and x > 0 for x in values):
            raise ConfigError('vehicle file %s: %r must be %s > 0 (%s; got %r)' % (
                path, key, '%d numbers' % length if length else 'a number', what, v))
        out[key] = tuple(float(x) for x in v) if length else float(v)
    _CACHE[path] = out
    return dict(out)


def vehicle_defaults(name, keys=SIM_KEYS):
    """
    Return a vehicle's numbers as parameter values (the inertia a list).

    :param name: a vehicle's name or file.
    :param keys: which numbers.
    :returns: dict.
    """
    v = load_vehicle(name)
    return {k: list(v[k]) if isinstance(v[k], tuple) else v[k] for k in keys}

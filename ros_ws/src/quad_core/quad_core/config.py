"""
Configuration without ROS: parameter tables and parameter files.

* :class:`quad_core.errors.ConfigError` (imported here too): every malformed parameter or
  configuration file, in a node or offline, raises it with a message naming the file and
  the key.
* :class:`Param` and :func:`check_values`: a node's parameters as a table (name, default,
  description with units, range). The node declares exactly these with descriptors
  (:func:`quad_core.node_utils.declare_table`); the offline runner and the YAML check read the
  same table, so a default is written once.
* :func:`node_params`: the parameters a list of ROS parameter files gives a node, with rcl's
  section matching (``/**``, ``/**/<name>``, ``<name>``, later files winning). rclpy's
  ``parameter_dict_from_yaml_file`` does not match ``/**/<name>`` wildcards (it takes exact
  keys only), and the offline runs must not need rclpy, so the matching is done here, once.
"""

import math
from dataclasses import dataclass

import yaml

from .errors import ConfigError


@dataclass(frozen=True)
class Param:
    """
    One declared parameter of a node or core.

    :param name: ROS parameter name (units in the name or the description).
    :param default: default value; its type is the parameter's type (None: set by the
        caller, e.g. from a core's parameter dataclass).
    :param description: description with units.
    :param lo: inclusive lower bound (numbers), or None.
    :param hi: inclusive upper bound (numbers), or None.
    :param length: required length of a float-array parameter, or None.
    :param positive: every element of an array must be > 0.
    :param field: field of a core's parameter dataclass the value goes to (default: name).
    """

    name: str
    default: object
    description: str
    lo: float = None
    hi: float = None
    length: int = None
    positive: bool = False
    field: str = None

    @property
    def key(self):
        """Return the dataclass field the value goes to."""
        return self.field or self.name


def _kind(v):
    if isinstance(v, bool):
        return bool
    if isinstance(v, int):
        return int
    if isinstance(v, float):
        return float
    if isinstance(v, str):
        return str
    if isinstance(v, (list, tuple)):
        return list
    return type(v)


def check_value(p, value, where):
    """
    Return ``value`` checked against the table entry ``p`` (ints widen to floats).

    :param p: :class:`Param`.
    :param value: the value given.
    :param where: text naming the file or node, used in the message.
    :returns: the value, with the parameter's type.
    :raises ConfigError: naming ``where`` and the key.
    """
    want = _kind(p.default)
    got = _kind(value)
    if want is float and got is int:
        value, got = float(value), float
    if want is list and got is list:
        items = list(value)
        if p.default and isinstance(p.default[0], float):
            if not all(_kind(x) in (int, float) for x in items):
                raise ConfigError('%s: %r must be a list of numbers (got %r)'
                                  % (where, p.name, value))
            items = [float(x) for x in items]
            if not all(math.isfinite(x) for x in items):
                raise ConfigError('%s: %r must be finite (got %r)' % (where, p.name, value))
            if p.positive and not all(x > 0.0 for x in items):
                raise ConfigError('%s: %r must be > 0 (got %r)' % (where, p.name, value))
        elif p.default and not all(_kind(x) is _kind(p.default[0]) for x in items):
            raise ConfigError('%s: %r must be a list of %s (got %r)'
                              % (where, p.name, _kind(p.default[0]).__name__, value))
        if p.length is not None and len(items) != p.length:
            raise ConfigError('%s: %r must have %d elements (got %d)'
                              % (where, p.name, p.length, len(items)))
        return items
    if got is not want:
        raise ConfigError('%s: %r must be of type %s (got %r)'
                          % (where, p.name, want.__name__, value))
    if want in (int, float):
        if want is float and not math.isfinite(value):
            raise ConfigError('%s: %r must be finite (got %r)' % (where, p.name, value))
        if (p.lo is not None and value < p.lo) or (p.hi is not None and value > p.hi):
            raise ConfigError('%s: %r = %r is out of range [%s, %s]'
                              % (where, p.name, value, p.lo, p.hi))
    return value


def check_values(table, values, where, allow_unknown=()):
    """
    Check a flat dict of parameter values against a table.

    :param table: iterable of :class:`Param`.
    :param values: dict name -> value.
    :param where: text naming the file or node.
    :param allow_unknown: further names that are accepted unchecked (e.g. ``use_sim_time``
        or another core's parameters in a shared file).
    :returns: dict name -> checked value.
    :raises ConfigError: for an unknown key, a wrong type or an out-of-range value.
    """
    by_name = {p.name: p for p in table}
    out = {}
    for k, v in values.items():
        if k in by_name:
            out[k] = check_value(by_name[k], v, where)
        elif k in allow_unknown or k == 'use_sim_time':
            out[k] = v
        else:
            raise ConfigError('%s: unknown parameter %r' % (where, k))
    return out


def defaults(table):
    """
    Return the defaults of a table as a dict.

    :param table: iterable of :class:`Param`.
    :returns: dict name -> default.
    """
    return {p.name: (list(p.default) if isinstance(p.default, (list, tuple)) else p.default)
            for p in table}


def with_defaults(table, values, where='parameters'):
    """
    Return the table's defaults updated with checked ``values``.

    :param table: iterable of :class:`Param`.
    :param values: dict of given values (unknown names are kept unchecked).
    :param where: text naming the source, for messages.
    :returns: dict.
    """
    names = {p.name for p in table}
    out = defaults(table)
    out.update(check_values(table, {k: v for k, v in values.items() if k in names}, where))
    out.update({k: v for k, v in values.items() if k not in names})
    return out


def flatten(d, prefix=''):
    """
    Return a nested dict with keys joined by dots, as ROS names nested parameters.

    :param d: dict.
    :param prefix: prefix of every key.
    :returns: flat dict.
    """
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(flatten(v, prefix + k + '.'))
        else:
            out[prefix + k] = v
    return out


def load_yaml(path):
    """
    Return the document of a YAML file.

    :param path: file.
    :returns: the parsed document.
    :raises ConfigError: naming the file when it cannot be read or parsed.
    """
    try:
        with open(path) as f:
            return yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError('%s: %s' % (path, exc))


def param_sections(path):
    """
    Return the sections of a ROS parameter file: node key -> flat parameters.

    :param path: YAML parameter file.
    :returns: dict.
    :raises ConfigError: naming the file and key when it is not a parameter file.
    """
    doc = load_yaml(path) or {}
    if not isinstance(doc, dict):
        raise ConfigError('%s: not a mapping of node names' % path)
    out = {}
    for key, section in doc.items():
        params = section.get('ros__parameters') if isinstance(section, dict) else None
        if not isinstance(params, dict):
            raise ConfigError('%s: section %r has no ros__parameters mapping' % (path, key))
        out[key] = flatten(params)
    return out


def section_applies(key, node_name):
    """
    Return whether a parameter-file section key applies to a node (any namespace).

    :param key: section key, e.g. ``/**``, ``/**/sim_node``, ``sim_node``.
    :param node_name: node name.
    :returns: bool.
    """
    return key.strip('/').split('/')[-1] in ('**', node_name)


def node_params(files, node_name):
    """
    Merge the parameters that ``files`` give a node, later files winning.

    Sections named ``/**``, ``/**/<node_name>`` or ``<node_name>`` apply.

    :param files: YAML parameter files.
    :param node_name: node name.
    :returns: flat dict (nested keys joined with dots, as ROS does).
    """
    out = {}
    for path in files:
        for key, params in param_sections(path).items():
            if section_applies(key, node_name):
                out.update(params)
    return out

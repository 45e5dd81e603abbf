"""
A campaign file, validated once, and its runs (no ROS, no Dask).

A campaign is a scenario with a base configuration and axes over it::

    name: graph_pairs
    scenario: formation          # formation | chapter2 | chapter3
    base: null                   # formation: a formation file (default: the installed one)
    set: {leader.information: thesis}   # dotted keys applied to every run
    duration_s: 20.0
    seed: 1
    repeat: 20                   # runs per grid point (each with its own draws)
    axes:
      - {name: information, key: leader.information, values: [thesis, extended]}   # a grid
      - {name: alpha1, key: estimator.alpha1, uniform: [3.0, 8.0]}                  # a draw
      - {name: digraphs, generator: digraph_pair}                                 # a generator
      - {name: case, cases: [{label: calm, set: {}},                              # named cases:
                             {label: gusty, set: {sim_node.d1_bound_mps2: 0.2}}]} # a grid of
                                                                                  # key sets
    metrics: [formation_rms_m, settle_s]
    success: {formation_rms_m: 0.02}
    time_limit_s: 60             # optional: a run past it is a row with status timeout
    runner: offline              # or graph: each run flown as a node graph in its own domain;
                                 # or package.module:function, another package's runner

Keys are dotted paths into the scenario's document: the formation file's keys for
``formation`` (``estimator.alpha1``, ``leader.information``), and ``sim_node.<parameter>`` or
``controller_node.<parameter>`` for the single-vehicle scenarios (``controller_node.lqr.q_pos``).
The grid axes (``values``, and ``cases``: named sets of keys, the table keeps the label)
multiply, in file order (the first axis outermost); every point is run ``repeat`` times; the
draws (uniform values and the generators, :mod:`quad_campaign.generators`) come from one
generator seeded by ``seed``, drawn in run order and axis order in the driver, so the runs, and
so the results table, are the same whichever machine or cluster runs them.
"""

import copy
import dataclasses
import hashlib
import itertools
import json
import math

import numpy as np

from quad_core.config import ConfigError, load_yaml

from .generators import GENERATORS

SCENARIOS = ('formation', 'chapter2', 'chapter3')
#: the keys of a campaign file (``set``, ``axes``, ... are optional)
KEYS = ('name', 'scenario', 'base', 'set', 'duration_s', 'seed', 'repeat', 'axes', 'metrics',
        'success', 'runner', 'time_limit_s')
#: ``offline``: the lock-step twin in the worker; ``graph``: the node graph, one flight per run
#: (``formation_flight`` in its own ROS domain, :func:`quad_campaign.runners.execute`); or
#: another package's runner, ``package.module:function`` (:func:`quad_campaign.runners.plugin`)
RUNNERS = ('offline', 'graph')
AXIS_KINDS = ('values', 'cases', 'uniform', 'generator')


@dataclasses.dataclass(frozen=True)
class Axis:
    """One axis of a campaign: a grid of values, a uniform draw, or a named generator."""

    #: its column in the table
    name: str
    #: the dotted key it sets (None for a generator, which sets its own keys)
    key: str
    #: ``values``, ``cases``, ``uniform`` or ``generator``
    kind: str
    #: the grid's values, the cases (label, {dotted key: value}), the draw's [low, high], or
    #: the generator's name
    spec: object
    #: a generator's options
    options: dict = dataclasses.field(default_factory=dict)


@dataclasses.dataclass(frozen=True)
class Campaign:
    """A campaign file, parsed and validated (:func:`load_campaign`)."""

    path: str
    name: str
    scenario: str
    base: str
    settings: dict
    duration_s: float
    seed: int
    repeat: int
    axes: tuple
    metrics: tuple
    success: dict
    runner: str = 'offline'
    #: wall seconds a run may take, or None (no limit)
    time_limit_s: float = None


@dataclasses.dataclass(frozen=True)
class Run:
    """One run of a campaign: its index, its axis values, and what it flies."""

    #: position in the campaign (0-based)
    index: int
    #: axis name -> value (JSON-able)
    values: dict
    #: the scenario's document with every key set (:func:`quad_campaign.runners.execute`)
    spec: dict

    def key(self, code_version):
        """
        Return the run's cache key: a hash of what it flies and of the code that flies it.

        :param code_version: :func:`quad_campaign.runners.code_version`.
        :returns: str (hex).
        """
        text = json.dumps([self.spec, code_version], sort_keys=True, default=_plain)
        return hashlib.sha256(text.encode()).hexdigest()[:24]


def _plain(x):
    """JSON form of numpy values."""
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError('not JSON: %r' % (x,))


def load_campaign(path):
    """
    Read and validate a campaign file.

    :param path: YAML file.
    :returns: :class:`Campaign`.
    :raises ConfigError: naming the file and the key at fault.
    """
    doc = load_yaml(path)

    def error(text):
        return ConfigError('%s: %s' % (path, text))
    if not isinstance(doc, dict):
        raise error('not a mapping')
    unknown = sorted(set(doc) - set(KEYS))
    if unknown:
        raise error('unknown key %r (known: %s)' % (unknown[0], ', '.join(KEYS)))
    scenario = doc.get('scenario', 'formation')
    if scenario not in SCENARIOS:
        raise error("'scenario' must be one of %s (got %r)" % (', '.join(SCENARIOS), scenario))
    runner = doc.get('runner', 'offline')
    if isinstance(runner, str) and ':' in runner:
        from .runners import plugin
        try:
            plugin(runner)
        except ValueError as exc:
            raise error("'runner': %s" % exc)
        if scenario != 'formation':
            raise error("'runner': %r flies formation campaigns (got scenario %r)"
                        % (runner, scenario))
    elif runner not in RUNNERS:
        raise error("'runner' must be one of %s, or package.module:function (got %r)"
                    % (', '.join(RUNNERS), runner))
    if runner == 'graph' and scenario != 'formation':
        raise error("'runner': graph flies formation campaigns (got scenario %r: its node "
                    "graph is scripts/fly_chapter2.sh or fly_chapter3.sh)" % scenario)
    settings = doc.get('set') or {}
    if not isinstance(settings, dict):
        raise error("'set' must map dotted keys to values")
    for k in settings:
        _check_key(k, scenario, error, 'set.' + str(k))
    duration = doc.get('duration_s', 20.0)
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) \
            or not math.isfinite(duration) or duration <= 0:
        raise error("'duration_s' must be a number > 0 (got %r)" % (duration,))
    limit = doc.get('time_limit_s')
    if limit is not None and (isinstance(limit, bool) or not isinstance(limit, (int, float))
                              or not math.isfinite(limit) or limit <= 0):
        raise error("'time_limit_s' must be a number > 0 (got %r)" % (limit,))
    seed, repeat = doc.get('seed', 0), doc.get('repeat', 1)
    for key, v, lo in (('seed', seed, 0), ('repeat', repeat, 1)):
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise error('%r must be an integer >= %d (got %r)' % (key, lo, v))
    axes = tuple(_axis(a, k, scenario, error) for k, a in enumerate(doc.get('axes') or []))
    names = [a.name for a in axes]
    if len(set(names)) != len(names):
        raise error('axes: two axes named %r' % next(n for n in names if names.count(n) > 1))
    metrics = doc.get('metrics') or []
    success = doc.get('success') or {}
    if not isinstance(metrics, list) or not all(isinstance(m, str) for m in metrics):
        raise error("'metrics' must be a list of metric names")
    if not isinstance(success, dict) or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in success.values()):
        raise error("'success' must map metric names to their largest allowed value")
    return Campaign(path=path, name=str(doc.get('name') or path), scenario=scenario,
                    base=doc.get('base'), settings=dict(settings), duration_s=float(duration),
                    seed=seed, repeat=repeat, axes=axes, metrics=tuple(metrics),
                    success=dict(success), runner=runner,
                    time_limit_s=None if limit is None else float(limit))


def _check_key(key, scenario, error, where):
    if not isinstance(key, str) or not key or any(not p for p in key.split('.')):
        raise error('%s: a dotted key expected (got %r)' % (where, key))
    if scenario != 'formation' and key.split('.')[0] not in ('sim_node', 'controller_node'):
        raise error('%s: %r: a %s key starts with sim_node. or controller_node.'
                    % (where, key, scenario))


def _axis(a, k, scenario, error):
    where = 'axes[%d]' % k
    if not isinstance(a, dict):
        raise error('%s: a mapping expected' % where)
    kinds = [x for x in AXIS_KINDS if x in a]
    if len(kinds) != 1:
        raise error('%s: exactly one of %s expected' % (where, ', '.join(AXIS_KINDS)))
    kind = kinds[0]
    unknown = sorted(set(a) - {'name', 'key', 'options', kind})
    if unknown:
        raise error('%s: unknown key %r' % (where, unknown[0]))
    if kind == 'generator':
        if a['generator'] not in GENERATORS:
            raise error('%s.generator: one of %s (got %r)'
                        % (where, ', '.join(sorted(GENERATORS)), a['generator']))
        if scenario != 'formation':
            raise error('%s.generator: the generators make formation files' % where)
        options = a.get('options') or {}
        if not isinstance(options, dict):
            raise error('%s.options: a mapping expected' % where)
        return Axis(str(a.get('name') or a['generator']), None, kind, a['generator'], options)
    if kind == 'cases':
        if not isinstance(a['cases'], list) or not a['cases']:
            raise error('%s.cases: a non-empty list of {label, set} expected' % where)
        return Axis(str(a.get('name') or 'case'), None, kind,
                    tuple(_case(c, j, scenario, error, where) for j, c in enumerate(a['cases'])))
    if 'key' not in a:
        raise error('%s: missing key %r' % (where, 'key'))
    _check_key(a['key'], scenario, error, where + '.key')
    spec = a[kind]
    if kind == 'values' and (not isinstance(spec, list) or not spec):
        raise error('%s.values: a non-empty list expected' % where)
    if kind == 'uniform' and not (
            isinstance(spec, list) and len(spec) == 2
            and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in spec)
            and spec[0] <= spec[1]):
        raise error('%s.uniform: [low, high] with low <= high expected (got %r)'
                    % (where, spec))
    return Axis(str(a.get('name') or a['key']), a['key'], kind, spec)


def _case(c, j, scenario, error, where):
    """Return one named case, (label, {dotted key: value}), checked."""
    at = '%s.cases[%d]' % (where, j)
    if not isinstance(c, dict) or set(c) - {'label', 'set'} or 'label' not in c:
        raise error('%s: {label: NAME, set: {dotted key: value}} expected' % at)
    settings = c.get('set') or {}
    if not isinstance(settings, dict):
        raise error('%s.set: a mapping of dotted keys expected' % at)
    for k in settings:
        _check_key(k, scenario, error, '%s.set.%s' % (at, k))
    return str(c['label']), dict(settings)


def set_key(doc, key, value):
    """
    Set a dotted key in a nested document (made where missing).

    :param doc: dict (changed).
    :param key: ``a.b.c``.
    :param value: the value.
    """
    parts = key.split('.')
    cur = doc
    for p in parts[:-1]:
        cur = cur.setdefault(p, {})
        if not isinstance(cur, dict):
            raise ConfigError('key %r: %r is not a mapping' % (key, p))
    cur[parts[-1]] = value


def expand(campaign, base_doc):
    """
    Return every run of a campaign, in order (a list of :func:`iter_runs`).

    :param campaign: :class:`Campaign`.
    :param base_doc: the scenario's base document.
    :returns: list of :class:`Run`.
    """
    return list(iter_runs(campaign, base_doc))


def size(campaign):
    """
    Return how many runs a campaign has (without making them).

    :param campaign: :class:`Campaign`.
    :returns: int.
    """
    n = campaign.repeat
    for a in campaign.axes:
        if a.kind in ('values', 'cases'):
            n *= len(a.spec)
    return n


def with_axis_values(campaign, values, **changes):
    """
    Return a campaign with some axes' values replaced (the axes' order and kinds kept).

    The one way a command narrows or widens a shipped campaign (the fault matrix's rows, the
    formation study's formations and flights, the convergence maps' grid).

    :param campaign: :class:`Campaign`.
    :param values: dict of an axis's name to its new values (a grid's values, or the cases).
    :param changes: other fields of the campaign to change (``duration_s``, ``settings``).
    :returns: :class:`Campaign`.
    :raises ConfigError: for a name that is not one of the campaign's axes.
    """
    names = [a.name for a in campaign.axes]
    unknown = sorted(set(values) - set(names))
    if unknown:
        raise ConfigError('%s: no axis %s (its axes: %s)'
                          % (campaign.path, ', '.join(unknown), ', '.join(names)))
    axes = tuple(dataclasses.replace(a, spec=list(values[a.name])) if a.name in values else a
                 for a in campaign.axes)
    return dataclasses.replace(campaign, axes=axes, **changes)


def iter_runs(campaign, base_doc):
    """
    Make a campaign's runs one after the other, in order.

    The driver holds one run's document at a time (a campaign of thousands of runs does not
    keep thousands of formation files); the draws are the same as in one list.

    :param campaign: :class:`Campaign`.
    :param base_doc: the scenario's base document (the formation file's YAML, or
        ``{'sim_node': {}, 'controller_node': {}}`` of overrides).
    :returns: iterator of :class:`Run`.
    """
    grid = [a for a in campaign.axes if a.kind in ('values', 'cases')]
    drawn = [a for a in campaign.axes if a.kind not in ('values', 'cases')]
    rng = np.random.default_rng(campaign.seed)
    index = 0
    points = list(itertools.product(*[a.spec for a in grid])) if grid else [()]
    for point in points:
        for _ in range(campaign.repeat):
            doc = copy.deepcopy(base_doc)
            for k, v in campaign.settings.items():
                set_key(doc, k, v)
            values = {}
            for a, v in zip(grid, point):
                if a.kind == 'cases':
                    v, settings = v
                    for k, x in settings.items():
                        set_key(doc, k, x)
                else:
                    set_key(doc, a.key, v)
                values[a.name] = v
            for a in drawn:
                if a.kind == 'uniform':
                    v = float(rng.uniform(a.spec[0], a.spec[1]))
                    set_key(doc, a.key, v)
                else:
                    v = GENERATORS[a.spec](doc, rng, **a.options)
                values[a.name] = v
            spec = {'scenario': campaign.scenario, 'doc': doc,
                    'duration_s': campaign.duration_s}
            if campaign.time_limit_s is not None:
                spec['time_limit_s'] = campaign.time_limit_s
            if campaign.metrics:
                spec['metrics'] = list(campaign.metrics)
            if campaign.runner != 'offline':
                # (a different runner is a different run, also in the cache)
                spec['runner'] = campaign.runner
            yield Run(index, values, spec)
            index += 1

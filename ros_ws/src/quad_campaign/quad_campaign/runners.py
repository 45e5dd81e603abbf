"""
What one campaign run flies and what it keeps (no ROS here, no Dask).

:func:`execute` is the task every worker runs: it never raises; a run that fails, or whose
metrics are not finite, comes back with its status and error, and the campaign goes on. The
offline runner flies the lock-step twin in the worker; the graph runner (``runner: graph``)
flies the run as a node graph, ``formation_flight`` in a process of its own in a free ROS
domain, and reads the same metrics from its bag (a lock-step graph equals the offline run, so
both runners give the same table; ``graph_vs_offline_m`` says how far apart they were).

A campaign may also name a runner of another package, ``package.module:function`` (the fault
matrix's ``quad_bench.fault_matrix:fly_run``): a function ``(doc, duration_s, deadline,
run_dir) -> metrics`` in a module that says which metrics it gives (``CAMPAIGN_METRICS``, name
-> what it is; ``CAMPAIGN_WORDS``, those that are words). Its package's source is part of the
runs' code version; ``run_dir`` is the folder it may keep the run's files in.
"""

import hashlib
import importlib
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
import traceback

import yaml

import numpy as np

from quad_analysis.metrics import flight_summary, formation_metrics
from quad_core.config import flatten, load_yaml
from quad_core.errors import TimeLimitExceeded
from quad_core.trajectories import make_trajectory
from quad_estimator.params import GAIN_NAMES
from quad_estimator.smc import network_bound
from quad_offline.lockstep import run_formation
from quad_topology.formation_config import formation_from_doc
from quad_topology.graphs import depth

#: the packages whose code decides a run's numbers (:func:`code_version`)
CODE_PACKAGES = ('quad_core', 'quad_sim', 'quad_control', 'quad_estimator', 'quad_topology',
                 'quad_offline', 'quad_analysis', 'quad_bringup', 'quad_campaign')

#: per scenario, the metrics a run can keep (name -> what it is)
METRICS = {
    'formation': {
        'formation_rms_m': 'worst agent: formation error RMS over [10, 20] s (m)',
        'settle_s': 'worst agent: estimate settle time to 5 cm (s)',
        'estimate_error_m': 'largest estimate error after 3 s (m)',
        'thrust_min_n': 'smallest thrust (N)', 'thrust_max_n': 'largest thrust (N)',
        'max_depth': 'the largest depth of the digraphs (hops from the leader)',
        'bound_s': 'the network bound on every estimate\'s convergence time (s; '
                   'quad_estimator.smc.network_bound: inf when beta1 <= the leader\'s '
                   'acceleration bound)',
        'graph_vs_offline_m': 'runner graph: the largest distance between the graph\'s and '
                              'the offline run\'s positions (m; 0: equal); offline: none',
    },
    'chapter2': {
        'max_error_after_20s_m': 'largest position error after 20 s (m)',
        'thrust_min_n': 'smallest thrust (N)', 'thrust_max_n': 'largest thrust (N)',
    },
}
METRICS['chapter3'] = dict(METRICS['chapter2'], **{
    'error_at_60s_m': 'position error at 60 s (m; none past the end)',
    'error_at_120s_m': 'position error at 120 s (m; none past the end)',
    'peak_abs_torque_nm': 'largest |torque| on any axis (N m)',
    'convergence': 'converged, bounded or diverged (quad_bringup.maps.classify)',
    'final_error_m': 'position error at the end (m; none when not finite)',
})
#: metrics that are words, not numbers
WORDS = ('convergence',)


#: metrics for which inf is an answer, not a failure (no bound: its assumption fails)
INFINITE_ALLOWED = ('bound_s',)


def base_document(campaign):
    """
    Return the scenario's base document a campaign's keys are set in.

    :param campaign: :class:`quad_campaign.campaign.Campaign`.
    :returns: dict: the formation file's YAML, or ``{'sim_node': {}, 'controller_node': {}}``.
    """
    if campaign.scenario == 'formation':
        from quad_bringup.scenario import default_formation_file
        return load_yaml(campaign.base or default_formation_file())
    return {'sim_node': {}, 'controller_node': {}}


def plugin(runner):
    """
    Return the function and metrics of a runner named ``package.module:function``.

    :param runner: the campaign's ``runner``.
    :returns: (function, metrics dict name -> description, words tuple).
    :raises ValueError: when the module, the function or its ``CAMPAIGN_METRICS`` is missing.
    """
    module_name, _, function = runner.partition(':')
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError('runner %r: no module %r (%s)' % (runner, module_name, exc))
    fn = getattr(module, function, None)
    metrics = getattr(module, 'CAMPAIGN_METRICS', None)
    if not callable(fn) or not isinstance(metrics, dict):
        raise ValueError('runner %r: %s needs a function %r and a dict CAMPAIGN_METRICS'
                         % (runner, module_name, function))
    return fn, dict(metrics), tuple(getattr(module, 'CAMPAIGN_WORDS', ()))


def is_plugin(runner):
    """Return whether a campaign's ``runner`` names another package's function."""
    return bool(runner) and ':' in runner


def metrics_of(campaign):
    """
    Return the metrics a campaign's runs can keep (name -> what it is).

    :param campaign: :class:`quad_campaign.campaign.Campaign`.
    :returns: dict.
    """
    if is_plugin(campaign.runner):
        return plugin(campaign.runner)[1]
    return METRICS[campaign.scenario]


def words_of(campaign):
    """Return the metrics of a campaign's runs that are words, not numbers."""
    return plugin(campaign.runner)[2] if is_plugin(campaign.runner) else WORDS


def code_version(runner=None):
    """
    Return a hash of the source of every package that decides a run's numbers.

    A change to any of them makes every cached run stale.

    :param runner: the campaign's runner (a plugin's package counts too).
    :returns: str (hex).
    """
    h = hashlib.sha256()
    extra = (runner.split('.')[0].split(':')[0],) if is_plugin(runner) else ()
    for name in CODE_PACKAGES + tuple(p for p in extra if p not in CODE_PACKAGES):
        folder = os.path.dirname(importlib.import_module(name).__file__)
        for root, dirs, files in sorted(os.walk(folder)):
            dirs.sort()
            for f in sorted(files):
                if f.endswith(('.py', '.pyx', '.pxd')):
                    with open(os.path.join(root, f), 'rb') as fh:
                        h.update(f.encode() + b'\0' + fh.read())
    return h.hexdigest()[:16]


#: wall seconds a graph run's flight gets to stop after SIGTERM before it is killed (the
#: harness stops every process within 10 s of a signal)
GRAPH_STOP_S = 15.0


def _formation(doc, duration_s, deadline):
    cfg = formation_from_doc(doc, '<campaign run>', gain_names=GAIN_NAMES)
    m = formation_metrics(run_formation(cfg, duration_s, deadline=deadline), cfg.offsets)
    return _formation_row(cfg, m)


def _formation_graph(doc, duration_s, deadline):
    """
    Fly one formation run as a node graph and return its row's metrics.

    :param doc: the formation file's document.
    :param duration_s: sim seconds.
    :param deadline: monotonic time past which the flight is stopped, or None.
    :returns: dict of metrics.
    :raises RuntimeError: when the flight fails or leaves no complete report.
    :raises TimeLimitExceeded: past the deadline.
    """
    cfg = formation_from_doc(doc, '<campaign run>', gain_names=GAIN_NAMES)
    with tempfile.TemporaryDirectory(prefix='quad-campaign-graph-') as tmp:
        path = os.path.join(tmp, 'formation.yaml')
        with open(path, 'w') as f:
            yaml.safe_dump(doc, f, sort_keys=False)
        run_dir = os.path.join(tmp, 'run')
        cmd = [sys.executable, '-m', 'quad_bringup.formation_flight', '--config', path,
               '--duration', repr(float(duration_s)), '--rtf', '0', '--run-dir', run_dir,
               '--domain-id', 'auto', '--no-figures']
        with open(os.path.join(tmp, 'flight.log'), 'w') as log:
            proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                    start_new_session=True)
            try:
                status = proc.wait(None if deadline is None
                                   else max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                stop_session(proc)
                raise TimeLimitExceeded('the graph flight ran past the time limit')
        metrics_path = os.path.join(run_dir, 'metrics.json')
        if not os.path.exists(metrics_path):
            with open(os.path.join(tmp, 'flight.log')) as f:
                tail = f.read().strip().splitlines()[-3:]
            raise RuntimeError('the graph flight ended with status %d and no metrics: %s'
                               % (status, ' | '.join(tail)))
        with open(metrics_path) as f:
            metrics = json.load(f)
    if not metrics.get('completed') or metrics.get('faults'):
        raise RuntimeError('the graph flight did not complete without faults: %s'
                           % '; '.join('t=%s %s %s' % (f['t_s'], f['node'], f['what'])
                                       for f in metrics.get('faults', [])[:3]))
    out = _formation_row(cfg, metrics['graph'])
    out['graph_vs_offline_m'] = metrics.get('max_graph_vs_offline_position_m')
    return out


def stop_session(proc):
    """End a graph flight: SIGTERM to its session (it stops its nodes), then SIGKILL."""
    for sig, wait_s in ((signal.SIGTERM, GRAPH_STOP_S), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(wait_s)
            return
        except subprocess.TimeoutExpired:
            continue


def _formation_row(cfg, m):
    """
    Return a formation run's metrics from its report (:func:`formation_metrics`'s keys).

    :param cfg: the run's :class:`~quad_topology.formation_config.Formation`.
    :param m: the offline run's metrics, or a graph flight's ``metrics['graph']``.
    :returns: dict.
    """
    rms = m['formation_error_rms_10_20s_m']
    lead = make_trajectory(cfg.leader_trajectory).sample(0.0)
    # (the estimators start with zero rate estimates)
    bound = network_bound(cfg.est_p0 - lead.p, -np.tile(lead.v, (cfg.n, 1)),
                          cfg.gains['alpha1'], cfg.gains['beta1'], cfg.accel_bound)
    return {'formation_rms_m': max(rms) if rms else None,
            'settle_s': max(m['estimate_settle_time_5cm_s']),
            'estimate_error_m': m['max_estimate_error_after_3s_m'],
            'thrust_min_n': m['thrust_min_n'], 'thrust_max_n': m['thrust_max_n'],
            'max_depth': int(max(max(depth(np.asarray(g))) for g in cfg.graphs)),
            'bound_s': bound}


def _single(scenario, doc, duration_s, deadline):
    from quad_bringup.scenario import Scenario
    from quad_bringup.single import fly_offline
    # (the keys below a node are its flat parameter names: controller_node.lqr.q_pos)
    flat = {k: flatten(v) for k, v in doc.items()}
    log, traj, _ = fly_offline(Scenario(scenario, sim=flat.get('sim_node', {}),
                                        controller=flat.get('controller_node', {})),
                               duration_s, deadline)
    s = flight_summary(log['t'], log['p'], log['psi'], log['thrust'], traj,
                       limits=log['limits'])
    out = {k: s.get(k) for k in METRICS['chapter2']}
    if scenario == 'chapter3':
        from quad_analysis.chapter3_report import arrays_from_offline
        from quad_bringup.chapter3 import disturbance_metrics
        from quad_bringup.maps import cell_result
        out.update(disturbance_metrics(arrays_from_offline(log)))
        cell = cell_result(log)
        out.update(convergence=cell['class'], final_error_m=cell['final_error_m'])
    return out


def execute(spec, run_dir=None):
    """
    Fly one run (offline, or as a node graph) and return its metrics (never raises).

    :param spec: :attr:`quad_campaign.campaign.Run.spec` (its ``metrics``, when given, are the
        ones checked for finite values).
    :param run_dir: a folder for the run's files (a plugin runner's; the others keep none).
    :returns: dict: ``status`` (``ok``, ``nan``: a metric not finite, ``error``, ``timeout``:
        past the campaign's ``time_limit_s``), ``error``
        (text or None), every metric of the scenario, ``wall_s``.
    """
    t0 = time.monotonic()
    limit = spec.get('time_limit_s')
    deadline = None if limit is None else t0 + limit
    try:
        if is_plugin(spec.get('runner')):
            out = plugin(spec['runner'])[0](spec['doc'], spec['duration_s'], deadline, run_dir)
        elif spec['scenario'] == 'formation':
            fly = _formation_graph if spec.get('runner') == 'graph' else _formation
            out = fly(spec['doc'], spec['duration_s'], deadline)
        else:
            out = _single(spec['scenario'], spec['doc'], spec['duration_s'], deadline)
    except Exception as exc:                    # a run's failure is a row, not the end
        last = traceback.extract_tb(exc.__traceback__)[-1]
        return {'status': 'timeout' if isinstance(exc, TimeLimitExceeded) else 'error',
                'error': '%s: %s (%s:%d)' % (
            type(exc).__name__, exc, os.path.basename(last.filename), last.lineno),
            'wall_s': time.monotonic() - t0}
    out = {k: (float(v) if isinstance(v, (float, np.floating)) else v) for k, v in out.items()}
    # (only the metrics the campaign keeps: a diverged map cell's errors are not finite, and
    # its class is the answer)
    kept = spec.get('metrics') or list(out)
    bad = [k for k in kept if isinstance(out.get(k), float) and not math.isfinite(out[k])
           and k not in INFINITE_ALLOWED]
    out.update(status='nan' if bad else 'ok',
               error='not finite: %s' % ', '.join(bad) if bad else None,
               wall_s=time.monotonic() - t0)
    return out

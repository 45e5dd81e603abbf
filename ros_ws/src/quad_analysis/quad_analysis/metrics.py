"""Summaries of a flight, the same functions for the offline and the node-graph runs (no ROS)."""

import numpy as np

from quad_core.rotations import wrap_angle


def sample_at(t, values, t_query):
    """
    Return the rows of ``values`` at the samples nearest to each query time.

    :param t: sorted sample times.
    :param values: array with one row per sample.
    :param t_query: query times.
    :returns: array.
    """
    idx = np.clip(np.searchsorted(t, np.asarray(t_query) - 1e-9), 0, len(t) - 1)
    return np.asarray(values)[idx]


def flight_summary(t, p, psi, thrust, reference, check_times=(20.0, 40.0, 60.0),
                   settle_s=20.0, limits=None):
    """
    Return the Chapter 2 figures of a flight.

    :param t: sample times (s).
    :param p: positions, one row per sample.
    :param psi: yaw angles.
    :param thrust: commanded thrust per sample (N).
    :param reference: trajectory with ``sample(t)``.
    :param check_times: times at which the position error is reported.
    :param settle_s: the largest error is taken over ``t >= settle_s``.
    :param limits: optional names of the active limits per sample (the offline log's): the
        summary then says how long each was active.
    :returns: dict of floats.
    """
    t = np.asarray(t)
    ref = [reference.sample(x) for x in t]
    pd = np.array([r.p for r in ref])
    psid = np.array([r.psi for r in ref])
    err = np.linalg.norm(np.asarray(p) - pd, axis=1)
    out = {'t_end_s': float(t[-1]), 'samples': int(len(t))}
    for tc in check_times:
        if tc <= t[-1] + 1e-9:
            out['error_at_%gs_m' % tc] = float(sample_at(t, err, [tc])[0])
    late = t >= settle_s - 1e-9
    out['max_error_after_%gs_m' % settle_s] = float(err[late].max()) if late.any() else None
    out['thrust_min_n'] = float(np.min(thrust))
    out['thrust_max_n'] = float(np.max(thrust))
    out['final_yaw_error_rad'] = float(wrap_angle(psi[-1] - psid[-1]))
    if limits is not None:
        dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
        names = sorted({n for lim in limits for n in lim})
        out['limit_active_s'] = {n: sum(n in lim for lim in limits) * dt for n in names}
    return out


def format_value(v):
    """
    Return a summary value as text: floats to 6 digits, lists joined, dicts as pairs.

    :param v: value.
    :returns: str.
    """
    if isinstance(v, float):
        return '%.6g' % v
    if isinstance(v, (list, tuple)):
        return ', '.join(format_value(x) for x in v) or 'none'
    if isinstance(v, dict):
        return ', '.join('%s %s' % (k, format_value(x)) for k, x in v.items()) or 'none'
    return str(v)


def format_summary(title, summary, width=28):
    """
    Return a printable block of a summary.

    :param title: heading.
    :param summary: dict (from :func:`flight_summary` or the Chapter 3 summary).
    :param width: width of the key column.
    :returns: str.
    """
    lines = [title]
    for k, v in summary.items():
        lines.append('  %-*s %s' % (width, k, format_value(v)))
    return '\n'.join(lines)


def nanmax(a):
    """
    Return the largest non-NaN element, or None when there is none.

    :param a: array.
    :returns: float or None.
    """
    a = np.asarray(a, dtype=float)
    a = a[~np.isnan(a)]
    return float(a.max()) if a.size else None


def nanmin(a):
    """
    Return the smallest non-NaN element, or None when there is none.

    :param a: array.
    :returns: float or None.
    """
    m = nanmax(-np.asarray(a, dtype=float))
    return None if m is None else -m


def estimate_errors(log):
    """
    Return every agent's distance from its estimate of the leader to the leader (m).

    :param log: arrays of :func:`formation_metrics`.
    :returns: (samples, agents) array.
    """
    return np.linalg.norm(log['est_p'] - log['p0'][:, None, :], axis=2)


def formation_errors(log, offsets):
    """
    Return every agent's formation error ``|p_i - p_0 - d_i0|`` (m).

    :param log: arrays of :func:`formation_metrics`.
    :param offsets: d_i0, (n, 3).
    :returns: (samples, agents) array.
    """
    return np.linalg.norm(log['p'] - log['p0'][:, None, :] - np.asarray(offsets)[None], axis=2)


def agents_in_formation(t, err, window_s=1.0, tol_m=0.05):
    """
    Return the agents (1-based) whose formation error stayed within ``tol_m`` at the end.

    Over the last ``window_s`` of ``t``, judged on the samples each agent has: a stamp at which
    an agent (or the leader) has no sample (NaN, a partial bag's) says nothing about it; an
    agent with no sample in the window is not in formation.

    :param t: stamps (s).
    :param err: (stamps, agents) formation errors (:func:`formation_errors`), NaN where none.
    :param window_s: the end's length (s).
    :param tol_m: the bound (m).
    :returns: list of int.
    """
    last = np.asarray(t) >= t[-1] - window_s
    out = []
    for i in range(err.shape[1]):
        e = err[last, i]
        e = e[np.isfinite(e)]
        if len(e) and np.all(e <= tol_m):
            out.append(i + 1)
    return out


def separations(p):
    """
    Return the distance between every two vehicles at every sample.

    :param p: positions, (T, n, 3) (NaN where a vehicle has no sample).
    :returns: (distances (T, pairs), pairs: list of (i, j), 1-based, i < j).
    """
    n = p.shape[1]
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    if not pairs:
        return np.zeros((p.shape[0], 0)), []
    i, j = np.array(pairs).T
    return np.linalg.norm(p[:, i] - p[:, j], axis=2), [(a + 1, b + 1) for a, b in pairs]


def min_separation(log):
    """
    Return the smallest distance between any two vehicles over a run, when and which.

    :param log: arrays with ``t`` and ``p`` (T, n, 3).
    :returns: dict ``min_separation_m``, ``min_separation_t_s``, ``min_separation_agents``
        (None for one vehicle or no sample).
    """
    d, pairs = separations(np.asarray(log['p'], dtype=float))
    none = {'min_separation_m': None, 'min_separation_t_s': None, 'min_separation_agents': None}
    if not pairs or not np.isfinite(d).any():
        return none
    k, q = np.unravel_index(np.nanargmin(d), d.shape)
    return {'min_separation_m': float(d[k, q]), 'min_separation_t_s': float(log['t'][k]),
            'min_separation_agents': list(pairs[q])}


def collisions(log, radius_m):
    """
    Return every pair of vehicles whose spheres met, with the first time they did.

    :param log: arrays with ``t`` and ``p``.
    :param radius_m: each vehicle's collision radius (a sphere round it, rotors included).
    :returns: list of {t_s, agents, separation_m} (separation at that first sample), by time.
    """
    d, pairs = separations(np.asarray(log['p'], dtype=float))
    out = []
    for q, pair in enumerate(pairs):
        with np.errstate(invalid='ignore'):
            k = np.nonzero(d[:, q] < 2.0 * radius_m)[0]
        if len(k):
            out.append({'t_s': round(float(log['t'][k[0]]), 3), 'agents': list(pair),
                        'separation_m': round(float(d[k[0], q]), 4)})
    return sorted(out, key=lambda c: c['t_s'])


def formation_metrics(log, offsets, est_deadline_s=3.0, window=(10.0, 20.0)):
    """
    Return the Chapter 4 figures of a run (offline or node graph).

    :param log: arrays as returned by :func:`quad_offline.lockstep.run_formation` (or read
        from a bag by :func:`quad_analysis.formation_report.read_bag`).
    :param offsets: d_i0, (n, 3).
    :param est_deadline_s: time by which estimates should be within 5 cm.
    :param window: interval of the formation-error RMS.
    :returns: dict.
    """
    t = log['t']
    est_err = estimate_errors(log)
    form_err = formation_errors(log, offsets)
    after = t >= est_deadline_s - 1e-9
    w = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    # a run with faults has NaN where an agent (or the leader) has no sample: each agent's
    # figures are over the samples it has, None when it has none
    ok = ~np.isnan(est_err)
    fok = ~np.isnan(form_err)

    def settle(i):
        ti, ei = t[ok[:, i]], est_err[ok[:, i], i]
        above = np.nonzero(ei > 0.05)[0]
        if not above.size:
            return 0.0 if ti.size else None
        return float(ti[above[-1] + 1]) if above[-1] + 1 < len(ti) else None

    def rms(i):
        e = form_err[w & fok[:, i], i]
        return float(np.sqrt(np.mean(e ** 2))) if e.size else None
    out = {
        't_end_s': float(t[-1]),
        'max_estimate_error_after_%gs_m' % est_deadline_s:
            nanmax(est_err[after]) if after.any() else None,
        'estimate_settle_time_5cm_s': [settle(i) for i in range(est_err.shape[1])],
        'max_yaw_estimate_error_after_%gs_rad' % est_deadline_s:
            nanmax(np.abs(log['est_psi'] - log['psi0'][:, None])[after])
            if after.any() else None,
        'formation_error_rms_%g_%gs_m' % window:
            [rms(i) for i in range(form_err.shape[1])] if w.any() else None,
        'thrust_min_n': nanmin(log['thrust']),
        'thrust_max_n': nanmax(log['thrust']),
        'graph_switches': int(np.count_nonzero(np.diff(log['graph']))),
        **min_separation(log),
    }
    if 'limit_active_s' in log:
        out['limit_active_s'] = log['limit_active_s']
    return out


FORMATION_FLOORS = {'estimate_within_5cm_by_3s': 0.05, 'offline_formation_rms_m': 0.02,
                    'graph_formation_rms_m': 0.03}
#: free-running (``--no-lockstep``): the graph's formation RMS over [10, 20] s per agent
FREE_RUNNING_FLOORS = {'graph_formation_rms_m': 0.05}


def formation_floors(lockstep=True):
    """
    Return the floors of a formation flight.

    :param lockstep: lock-step (:data:`FORMATION_FLOORS`) or free-running
        (:data:`FREE_RUNNING_FLOORS`).
    :returns: dict.
    """
    return FORMATION_FLOORS if lockstep else FREE_RUNNING_FLOORS


def formation_floors_pass(metrics, lockstep=True):
    """
    Return whether the Chapter 4 floors hold in a report's metrics.

    :param metrics: from :func:`quad_analysis.formation_report.make_report`.
    :param lockstep: the flight was lock-step (else only :data:`FREE_RUNNING_FLOORS`).
    :returns: bool.
    """
    if not lockstep:
        rms = (metrics.get('graph') or {}).get('formation_error_rms_10_20s_m')
        return bool(rms) and all(r is not None and r <= FREE_RUNNING_FLOORS[
            'graph_formation_rms_m'] for r in rms)
    ok = True
    for run, rms_floor in (('graph', FORMATION_FLOORS['graph_formation_rms_m']),
                           ('offline', FORMATION_FLOORS['offline_formation_rms_m'])):
        m = metrics.get(run)
        if not m:
            ok = False
            continue
        e = m.get('max_estimate_error_after_3s_m')
        rms = m.get('formation_error_rms_10_20s_m')
        ok = ok and e is not None and e < FORMATION_FLOORS['estimate_within_5cm_by_3s']
        ok = ok and rms is not None and all(r is not None and r <= rms_floor for r in rms)
    return ok

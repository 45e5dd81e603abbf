"""Summaries of a single-vehicle flight, the same function for the offline and graph runs."""

import numpy as np

from quad_core.rotations import wrap_angle


def sample_at(t, values, t_query):
    """Return the rows of ``values`` at the samples nearest to each query time.

    :param t: sorted sample times.
    :param values: array with one row per sample.
    :param t_query: query times.
    :returns: array.
    """
    idx = np.clip(np.searchsorted(t, np.asarray(t_query) - 1e-9), 0, len(t) - 1)
    return np.asarray(values)[idx]


def flight_summary(t, p, psi, thrust, reference, check_times=(20.0, 40.0, 60.0),
                   settle_s=20.0):
    """Return the Chapter 2 figures of a flight.

    :param t: sample times (s).
    :param p: positions, one row per sample.
    :param psi: yaw angles.
    :param thrust: commanded thrust per sample (N).
    :param reference: trajectory with ``sample(t)``.
    :param check_times: times at which the position error is reported.
    :param settle_s: the largest error is taken over ``t >= settle_s``.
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
    return out


def format_value(v):
    """Return a summary value as text: floats to 6 digits, lists joined, dicts as pairs.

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
    """Return a printable block of a summary.

    :param title: heading.
    :param summary: dict (from :func:`flight_summary` or the Chapter 3 summary).
    :param width: width of the key column.
    :returns: str.
    """
    lines = [title]
    for k, v in summary.items():
        lines.append('  %-*s %s' % (width, k, format_value(v)))
    return '\n'.join(lines)

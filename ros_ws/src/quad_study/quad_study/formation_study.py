"""
The thesis's information on formations nobody tuned: a seeded study, offline (no rclpy).

``formation_study --count N --seed S`` (``scripts/study.sh``) draws N formation files with
the keys of the default file and no ``controller`` section (the formation defaults in code):
3-16 agents, offsets up to 2 m, initial estimate errors up to 5 m, two to four switching
digraphs in which the leader reaches every agent (a random spanning tree plus extra edges;
in a third of the formations the first digraph is a chain through all agents, so depth up to
the number of agents). Each flies offline for 20 s three times: with the thesis's information
(the follower derives its feed-forward with the Kalman filter, the default), with the
thesis's information and the polynomial fit (the baseline), and with the extended
information. It writes one row per formation, flight and agent (``study.csv``, ``study.json``
with the summary), a figure of each agent's formation RMS over [10, 20] s against its depth
(``formation_study.png``), the drawn files (``formations/NNN.yaml``), and checks the floors.
``--rate HZ`` flies every file at that exchange (and control) rate instead of the default
file's (``estimator.rate_hz``); ``--flights`` flies a subset of :data:`FLIGHTS`. The flights
run on Dask as a campaign (``share/quad_study/campaigns/formation_study.yaml``, runner
:func:`fly_run`; its cache, table and report in ``<out>/campaign``: a study run again in the
same folder flies only what it has not). The floors:

* ``thesis_vs_extended``: no agent's thesis-information RMS above 2 times its
  extended-information RMS plus 1 cm;
* ``shallow_within_3cm``: of the formations whose digraphs are at most 5 hops deep, at
  least 90 % have every agent within 3 cm RMS.
"""

import argparse
import csv
import json
import math
import copy
import functools
import os
import tempfile

import numpy as np
import yaml

from quad_analysis.metrics import formation_metrics
from quad_analysis.plotting import plt
from quad_bringup.scenario import share_file
from quad_offline.lockstep import run_formation
from quad_topology.formation_config import load_formation
from quad_topology.graphs import depth, random_reaching_graph

#: the flights of each formation: name -> (leader.information, controller section)
FLIGHTS = {
    'thesis': ('thesis', None),
    'thesis_fit': ('thesis', {'reference_derivatives': 'fit'}),
    'extended': ('extended', None),
}
#: the floors (see the module docstring)
RATIO, PLUS_M = 2.0, 0.01
SHALLOW_DEPTH, SHALLOW_RMS_M, SHALLOW_SHARE = 5, 0.03, 0.9


def _chain(n, order):
    a = np.zeros((n, n + 1))
    prev = 0
    for i in order:
        a[i - 1, prev] = 1.0
        prev = int(i)
    return a


def draw_formation(base, rng):
    """
    Return a random formation file (a dict with the keys of ``base``, no controller section).

    :param base: the default formation file, as loaded YAML.
    :param rng: numpy Generator.
    :returns: dict.
    """
    doc = {k: v for k, v in base.items() if k != 'controller'}
    doc = yaml.safe_load(yaml.safe_dump(doc))       # (a deep copy)
    n = int(rng.integers(3, 17))
    graphs = [random_reaching_graph(n, rng, extra_edge_p=float(rng.uniform(0.0, 0.15)))
              for _ in range(int(rng.integers(2, 5)))]
    if rng.random() < 1.0 / 3.0:
        graphs[0] = _chain(n, rng.permutation(np.arange(1, n + 1)))
    p0 = rng.uniform([-3.0, -3.0, 0.5], [3.0, 3.0, 2.0], (n, 3))
    r, ang = rng.uniform(0.0, 2.0, n), rng.uniform(0.0, 2.0 * np.pi, n)
    dz = rng.uniform(-0.5, 0.5, n)
    scale = np.minimum(1.0, 2.0 / np.sqrt(r * r + dz * dz))
    offsets = np.stack([r * np.cos(ang), r * np.sin(ang), dz], 1) * scale[:, None]
    e = rng.normal(size=(n, 3))
    e *= rng.uniform(0.0, 5.0, (n, 1)) / np.linalg.norm(e, axis=1)[:, None]
    doc['n'] = n
    doc['graphs'] = [g.astype(int).tolist() for g in graphs]
    doc['agents'] = {'initial_position_m': p0.tolist(),
                     'initial_yaw_rad': rng.uniform(-1.0, 1.0, n).tolist(),
                     'offsets_m': offsets.tolist()}
    doc['initial_estimates'] = {'position_m': (p0 + e).tolist(),
                                'yaw_rad': rng.uniform(-1.0, 1.0, n).tolist()}
    return doc


def draw_formations(count, seed):
    """
    Return ``count`` formation files drawn from ``seed`` (the same for the same arguments).

    :param count: number of formations.
    :param seed: generator seed.
    :returns: list of dicts.
    """
    base = yaml.safe_load(open(share_file('quad_topology', 'config', 'formation.yaml')))
    rng = np.random.default_rng(seed)
    return [draw_formation(base, rng) for _ in range(count)]


def fly(doc, flight, duration_s=20.0, rate_hz=None):
    """
    Fly one formation file offline as ``flight``; return one row per agent.

    :param doc: formation file (dict).
    :param flight: a key of :data:`FLIGHTS`.
    :param duration_s: sim seconds.
    :param rate_hz: exchange and control rate (default: the file's ``estimator.rate_hz``).
    :returns: list of dicts (agent, depth, rms_m, ...).
    """
    information, controller = FLIGHTS[flight]
    doc = dict(doc, leader=dict(doc['leader'], information=information))
    if rate_hz is not None:
        doc['estimator'] = dict(doc.get('estimator') or {}, rate_hz=float(rate_hz))
    if controller:
        doc['controller'] = controller
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, 'formation.yaml')
        with open(path, 'w') as f:
            yaml.safe_dump(doc, f)
        cfg = load_formation(path)
    m = formation_metrics(run_formation(cfg, duration_s), cfg.offsets)
    hops = np.max([depth(g) for g in cfg.graphs], axis=0)
    return [{'flight': flight, 'n': cfg.n, 'rate_hz': float(cfg.estimator_rate_hz),
             'agent': i + 1, 'depth': int(hops[i]),
             'formation_depth': int(hops.max()), 'rms_m': float(rms),
             'estimate_error_after_3s_m': float(m['max_estimate_error_after_3s_m'])}
            for i, rms in enumerate(m['formation_error_rms_10_20s_m'])]


#: what a campaign run of the study keeps (:func:`quad_campaign.runners.plugin`)
CAMPAIGN_METRICS = {'worst_rms_m': 'the worst agent\'s formation RMS over [10, 20] s (m)',
                    'n': 'agents'}
#: the shipped campaign of the study (``share/quad_study/campaigns``)
CAMPAIGN_FILE = 'formation_study.yaml'


@functools.lru_cache(maxsize=4)
def _drawn(count, seed):
    return draw_formations(count, seed)


def fly_run(doc, duration_s, deadline, run_dir):
    """
    Fly one formation of the study with one flight (the study campaign's runner).

    :param doc: the campaign run's document: its ``study`` section names the draw
        (``count``, ``seed``), the ``formation`` and the ``flight``, and ``rate_hz`` (or None).
    :param duration_s: sim seconds.
    :param deadline: unused (a study flight has no time limit).
    :param run_dir: unused.
    :returns: dict: ``worst_rms_m``, ``n`` and ``detail``, the flight's rows (one per agent).
    """
    st = doc['study']
    k = int(st['formation'])
    rows = [dict(row, formation=k) for row in fly(
        copy.deepcopy(_drawn(int(st['count']), int(st['seed']))[k]), st['flight'], duration_s,
        st.get('rate_hz'))]
    return {'worst_rms_m': max(r['rms_m'] for r in rows), 'n': len(rows), 'detail': rows}


def study_campaign(count, seed, duration_s=20.0, rate_hz=None, flights=None):
    """
    Return the study as a campaign: every formation times every flight.

    :param count: formations.
    :param seed: generator seed.
    :param duration_s: sim seconds per flight.
    :param rate_hz: exchange and control rate (default: each file's).
    :param flights: the keys of :data:`FLIGHTS` to fly (default: all).
    :returns: :class:`quad_campaign.campaign.Campaign`.
    """
    from quad_campaign.campaign import load_campaign, with_axis_values
    c = load_campaign(share_file('quad_study', 'campaigns', CAMPAIGN_FILE))
    return with_axis_values(
        c, {'formation': range(count), 'flight': flights or FLIGHTS},
        settings={'study.count': int(count), 'study.seed': int(seed),
                  'study.rate_hz': None if rate_hz is None else float(rate_hz)},
        duration_s=float(duration_s))


def run_study(count, seed, duration_s=20.0, processes=None, progress=True, rate_hz=None,
              flights=None, out_dir=None):
    """
    Fly every formation of the study with every flight of :data:`FLIGHTS`, on Dask.

    The study is a campaign (:func:`study_campaign`, run by
    :func:`quad_campaign.cli.run_campaign`: a local cluster of ``processes`` workers, its
    cache, table and report in ``out_dir``/campaign).

    :param count: formations.
    :param seed: generator seed.
    :param duration_s: sim seconds per flight.
    :param processes: worker processes (default: the machine's cores).
    :param progress: print the campaign's progress bar.
    :param rate_hz: exchange and control rate (default: each file's).
    :param flights: the keys of :data:`FLIGHTS` to fly (default: all).
    :param out_dir: the study's folder (None: a temporary one).
    :returns: list of row dicts, sorted by formation, flight and agent.
    :raises RuntimeError: when a flight failed.
    """
    from quad_campaign.cli import run_campaign
    campaign = study_campaign(count, seed, duration_s, rate_hz, flights)
    with tempfile.TemporaryDirectory(prefix='quad-study-') as tmp:
        folder = os.path.join(out_dir or tmp, 'campaign')
        table, _ = run_campaign(campaign.path, folder, workers=processes, progress=progress,
                                resume=True, campaign=campaign)
    bad = [r for r in table if r['status'] != 'ok']
    if bad:
        raise RuntimeError('%d flight(s) failed, the first: run %d, %s'
                           % (len(bad), bad[0]['run'], bad[0]['error']))
    rows = [row for r in table for row in r['detail']]
    order = list(FLIGHTS)
    return sorted(rows, key=lambda r: (r['formation'], order.index(r['flight']), r['agent']))


def summarize(rows):
    """
    Return the study's floors and distributions.

    :param rows: rows of :func:`run_study`.
    :returns: dict.
    """
    by = {}
    for r in rows:
        by[(r['formation'], r['flight'], r['agent'])] = r
    formations = sorted({r['formation'] for r in rows})
    flown = [f for f in FLIGHTS if any(r['flight'] == f for r in rows)]
    out = {'formations': len(formations), 'flights': {}}
    for flight in flown:
        rms = np.array([r['rms_m'] for r in rows if r['flight'] == flight])
        worst = {k: max(r['rms_m'] for r in rows if r['flight'] == flight
                        and r['formation'] == k) for k in formations}
        deep = {k: next(r['formation_depth'] for r in rows if r['formation'] == k)
                for k in formations}
        shallow = [k for k in formations if deep[k] <= SHALLOW_DEPTH]
        within = [k for k in shallow if worst[k] <= SHALLOW_RMS_M]
        s = {'agents': int(rms.size), 'rms_median_m': float(np.median(rms)),
             'rms_p90_m': float(np.percentile(rms, 90)), 'rms_max_m': float(rms.max()),
             'shallow_formations': len(shallow),
             'shallow_within_3cm_share': len(within) / len(shallow) if shallow else None}
        if flight != 'extended':
            s['floors'] = {'shallow_within_3cm': bool(shallow) and
                           len(within) >= SHALLOW_SHARE * len(shallow)}
            if 'extended' in flown:     # (the first floor needs the extended flight)
                over = [(k, a) for (k, f, a), r in by.items() if f == flight and r['rms_m'] >
                        RATIO * by[(k, 'extended', a)]['rms_m'] + PLUS_M]
                s['agents_over_2x_extended_plus_1cm'] = len(over)
                s['floors'] = dict(thesis_vs_extended=not over, **s['floors'])
        out['flights'][flight] = s
    return out


def plot_study(rows, path):
    """
    Draw each agent's formation RMS against its depth, per flight.

    :param rows: rows of :func:`run_study`.
    :param path: PNG file.
    """
    fig, ax = plt.subplots(figsize=(8, 4.5))
    shift = {'thesis': 0.0, 'thesis_fit': -0.22, 'extended': 0.22}
    for flight, colour in zip(FLIGHTS, ('C0', 'C3', 'C2')):
        if not any(r['flight'] == flight for r in rows):
            continue
        d = np.array([r['depth'] for r in rows if r['flight'] == flight], dtype=float)
        rms = np.array([r['rms_m'] for r in rows if r['flight'] == flight]) * 100.0
        ax.scatter(d + shift[flight], rms, s=6, alpha=0.35, color=colour, label=flight)
        depths = sorted(set(d))
        ax.plot(np.array(depths) + shift[flight],
                [np.median(rms[d == k]) for k in depths], '-', color=colour, lw=1.5)
    ax.axhline(SHALLOW_RMS_M * 100.0, color='k', lw=0.6, ls=':')
    ax.set_yscale('log')
    ax.set_xlabel('agent depth: most hops from the leader over the digraphs')
    ax.set_ylabel('formation RMS over [10, 20] s (cm)')
    ax.set_title('%d random formations (dots: agents, lines: medians)'
                 % len({r['formation'] for r in rows}))
    ax.legend(loc='upper left')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_formations(docs, out_dir):
    """
    Write each drawn formation file as ``formations/NNN.yaml`` (NNN: the rows' ``formation``).

    Any of them flies as the node graph with ``scripts/fly.sh --config FILE`` and offline with
    ``scripts/offline.sh --scenario formation --config FILE``.

    :param docs: :func:`draw_formations` result.
    :param out_dir: the study's folder.
    """
    folder = os.path.join(out_dir, 'formations')
    os.makedirs(folder, exist_ok=True)
    for k, doc in enumerate(docs):
        with open(os.path.join(folder, '%03d.yaml' % k), 'w') as f:
            yaml.safe_dump(doc, f, default_flow_style=None, sort_keys=False)


def write_study(rows, summary, out_dir):
    """
    Write ``study.csv``, ``study.json`` and ``formation_study.png`` to ``out_dir``.

    :param rows: rows of :func:`run_study`.
    :param summary: :func:`summarize` of them.
    :param out_dir: folder (made if missing).
    """
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, 'study.csv'), 'w', newline='') as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    with open(os.path.join(out_dir, 'study.json'), 'w') as f:
        json.dump({'summary': summary, 'rows': rows}, f, indent=1)
    plot_study(rows, os.path.join(out_dir, 'formation_study.png'))


def format_summary(summary):
    """
    Return the summary as lines of text.

    :param summary: :func:`summarize` result.
    :returns: str.
    """
    lines = ['%d formations' % summary['formations']]
    for flight, s in summary['flights'].items():
        text = ('%-10s agents %4d  RMS median %.2f cm, p90 %.2f cm, max %.2f cm; depth <= %d: '
                '%s of %d formations all within 3 cm'
                % (flight, s['agents'], 100 * s['rms_median_m'], 100 * s['rms_p90_m'],
                   100 * s['rms_max_m'], SHALLOW_DEPTH,
                   '-' if s['shallow_within_3cm_share'] is None
                   else '%.0f %%' % (100 * s['shallow_within_3cm_share']),
                   s['shallow_formations']))
        if 'floors' in s:
            if 'agents_over_2x_extended_plus_1cm' in s:
                text += '; agents over 2x extended + 1 cm: %d' % (
                    s['agents_over_2x_extended_plus_1cm'])
            text += '; floors %s' % (
                ', '.join('%s %s' % (k, 'PASS' if v else 'FAIL')
                          for k, v in s['floors'].items()))
        lines.append(text)
    return '\n'.join(lines)


def main(argv=None):
    """Entry point of ``ros2 run quad_study formation_study``."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0].strip())
    ap.add_argument('--count', type=int, default=100, help='formations (default 100)')
    ap.add_argument('--seed', type=int, default=1, help='generator seed (default 1)')
    ap.add_argument('--duration', type=float, default=20.0, help='sim seconds per flight')
    ap.add_argument('--processes', type=int, default=None, help='worker processes')
    ap.add_argument('--rate', type=float, default=None, metavar='HZ',
                    help="exchange and control rate (default: the files' estimator.rate_hz)")
    ap.add_argument('--flights', default=','.join(FLIGHTS),
                    help='comma-separated subset of %s' % ', '.join(FLIGHTS))
    ap.add_argument('--out', default='runs/formation_study', help='output folder')
    a = ap.parse_args(argv)
    if a.count < 1 or a.duration < 10.0:
        ap.error('--count must be >= 1 and --duration >= 10 (the RMS window starts at 10 s)')
    if a.rate is not None and not (math.isfinite(a.rate) and a.rate > 0.0):
        ap.error('--rate must be a number > 0 (got %r)' % a.rate)
    flights = [f for f in a.flights.split(',') if f]
    bad = [f for f in flights if f not in FLIGHTS]
    if bad or not flights:
        ap.error('--flights: unknown %s (known: %s)'
                 % (', '.join(bad) or '(none given)', ', '.join(FLIGHTS)))
    rows = run_study(a.count, a.seed, a.duration, a.processes, rate_hz=a.rate,
                     flights=flights, out_dir=a.out)
    summary = summarize(rows)
    write_study(rows, summary, a.out)
    docs = draw_formations(a.count, a.seed)
    if a.rate is not None:
        for d in docs:
            d['estimator'] = dict(d.get('estimator') or {}, rate_hz=float(a.rate))
    write_formations(docs, a.out)
    print(format_summary(summary))
    print('written: %s' % ', '.join(os.path.join(a.out, f) for f in (
        'study.csv', 'study.json', 'formation_study.png', 'formations/')))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())

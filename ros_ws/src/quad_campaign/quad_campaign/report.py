"""
A campaign's report: ``campaign.html`` with PNG figures (no ROS).

Per axis, the distribution of the first numeric metric per value (a box per value of a grid axis, a
scatter against a drawn one) and the success rate per value with its 95 % Wilson interval;
the worst runs, each with the command that replays it offline and the one that flies it as a
node graph (a formation's runs: its formation file is written beside the report).
"""

import html
import json
import math
import os

import yaml

from quad_analysis.plotting import plt

from .campaign import iter_runs
from .runners import base_document, is_plugin, words_of


def wilson(k, n, z=1.96):
    """
    Return the 95 % Wilson score interval of a success rate k / n.

    :returns: (low, high), or (None, None) for n = 0.
    """
    if n == 0:
        return None, None
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def succeeded(row, success):
    """Return whether a run succeeded: it ran, and every ``success`` metric is within bound."""
    return row['status'] == 'ok' and all(
        row.get(m) is not None and row[m] <= bound for m, bound in success.items())


def success_rates(table_rows, axis, success):
    """
    Return the success rate per value of one axis.

    :returns: list of (value, successes, runs, low, high).
    """
    by = {}
    for r in table_rows:
        by.setdefault(r[axis], []).append(succeeded(r, success))
    return [(v, sum(s), len(s)) + wilson(sum(s), len(s))
            for v, s in sorted(by.items(), key=lambda kv: str(kv[0]))]


def _figure(table_rows, axis, metric, path):
    values = [r[axis] for r in table_rows if r.get(metric) is not None]
    ys = [r[metric] for r in table_rows if r.get(metric) is not None]
    fig, ax = plt.subplots(figsize=(7, 4))
    if values and all(isinstance(v, (int, float)) for v in values) and len(set(values)) > 8:
        ax.plot(values, ys, '.', ms=4)
    else:
        keys = sorted(set(map(str, values)))
        ax.boxplot([[y for v, y in zip(values, ys) if str(v) == k] for k in keys])
        ax.set_xticks(range(1, len(keys) + 1), keys, rotation=30, fontsize=7)
    ax.set_xlabel(axis)
    ax.set_ylabel(metric)
    ax.set_title('%s per %s (%d runs)' % (metric, axis, len(ys)))
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def replay_commands(campaign, run, out_dir):
    """
    Return the commands that replay one run offline and fly it as a node graph.

    A formation's run: its formation file is written to ``worst/run_<k>.yaml``; the
    single-vehicle scenarios and another package's runner replay through ``campaign.sh
    --only``.

    :returns: (offline command, graph command or None).
    """
    only = './scripts/campaign.sh %s --only %d' % (campaign.path, run.index)
    if campaign.scenario != 'formation' or is_plugin(campaign.runner):
        return only, None
    path = os.path.join(out_dir, 'worst', 'run_%d.yaml' % run.index)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, 'w') as f:
        yaml.safe_dump(run.spec['doc'], f, default_flow_style=None, sort_keys=False)
    d = campaign.duration_s
    return (only + '   # or: ./scripts/offline.sh --scenario formation --config %s '
            '--duration %g' % (path, d),
            './scripts/fly.sh --config %s --duration %g --rtf 0' % (path, d))


def bound_violations(table_rows):
    """
    Return the runs whose estimates settled later than the network bound allows.

    Only runs where the bound's assumption holds (a finite bound: beta1 above the leader's
    acceleration bound; the generated digraphs let the leader reach every agent) count.

    :returns: list of rows.
    """
    return [r for r in table_rows if r.get('bound_s') is not None
            and math.isfinite(r['bound_s']) and r.get('settle_s') is not None
            and r['settle_s'] > r['bound_s']]


def _bound_section(table_rows):
    if not any(r.get('bound_s') is not None for r in table_rows):
        return []
    bad = bound_violations(table_rows)
    held = [r for r in table_rows if r.get('bound_s') is not None
            and math.isfinite(r['bound_s']) and r.get('settle_s') is not None]
    out = ['<h2>Settle time against the network bound</h2>',
           '<p>%d runs with a finite bound; the estimates settled (5 cm) within it in %d; '
           'runs where they did not: %s</p>' % (len(held), len(held) - len(bad), ', '.join(
               'run %d (%.2f s > %.2f s)' % (r['run'], r['settle_s'], r['bound_s'])
               for r in bad) or 'none')]
    return out


def write_report(campaign, table_rows, metric_names, out_dir, worst_n=5):
    """
    Write ``campaign.html`` and its figures in ``out_dir``.

    :returns: the page's path.
    """
    # (the first metric that is a number: a word, as a map cell's class, has no box)
    words = words_of(campaign)
    first = next((m for m in metric_names if m not in words), None)
    parts = ['<!DOCTYPE html><html><head><meta charset="utf-8"><title>%s</title></head>'
             '<body><h1>Campaign %s</h1>' % ((html.escape(campaign.name),) * 2),
             '<p>%s, %d runs (%d ok), %g s each; file <code>%s</code></p>' % (
                 campaign.scenario, len(table_rows),
                 sum(r['status'] == 'ok' for r in table_rows), campaign.duration_s,
                 html.escape(str(campaign.path)))]
    for a in campaign.axes:
        parts.append('<h2>%s</h2>' % html.escape(a.name))
        if first is not None:
            png = 'fig_%s.png' % a.name
            _figure(table_rows, a.name, first, os.path.join(out_dir, png))
            parts.append('<img src="%s" alt="%s">' % (png, png))
        if campaign.success:
            parts.append('<table border="1"><tr><th>%s</th><th>success</th><th>runs</th>'
                         '<th>95 %% interval</th></tr>' % html.escape(a.name))
            for v, k, n, lo, hi in success_rates(table_rows, a.name, campaign.success):
                parts.append('<tr><td>%s</td><td>%d</td><td>%d</td><td>%.2f-%.2f</td></tr>'
                             % (html.escape(str(v)), k, n, lo, hi))
            parts.append('</table>')
    if first is not None:
        ranked = sorted((r for r in table_rows if r.get(first) is not None),
                        key=lambda r: -r[first])[:worst_n]
        failed = [r for r in table_rows if r['status'] != 'ok']
        parts.append('<h2>Worst runs by %s</h2><ul>' % html.escape(first))
        # (the listed runs made again: the driver kept no run's document)
        wanted = {r['run'] for r in failed + ranked}
        runs = {run.index: run for run in iter_runs(campaign, base_document(campaign))
                if run.index in wanted}
        for r in failed + ranked:
            off, graph = replay_commands(campaign, runs[r['run']], out_dir)
            parts.append('<li>run %d: %s = %s (%s)<br><code>%s</code>%s</li>' % (
                r['run'], html.escape(first), r.get(first), html.escape(r['status']),
                html.escape(off), '' if graph is None else
                '<br><code>%s</code>' % html.escape(graph)))
        parts.append('</ul>')
    parts += _bound_section(table_rows)
    parts.append('<h2>Success criteria</h2><pre>%s</pre></body></html>'
                 % html.escape(json.dumps(campaign.success)))
    path = os.path.join(out_dir, 'campaign.html')
    with open(path, 'w') as f:
        f.write('\n'.join(parts))
    return path

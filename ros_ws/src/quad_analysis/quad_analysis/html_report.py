"""
``report.html``: one self-contained page per run folder (pure: no rclpy).

The configuration, the metrics of the node graph beside the offline run, the floors with
PASS/FAIL, the faults and diagnostics, and every figure inline (PNG as a data URI), so that
the one file can be mailed or archived without the folder.
"""

import base64
import html
import json
import os

STYLE = """body{font-family:sans-serif;max-width:70em;margin:1em auto;padding:0 1em}
table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;padding:2px 6px;
text-align:left;vertical-align:top}th{background:#eee}.pass{color:#070}.fail{color:#b00}
img{max-width:100%;border:1px solid #ddd;margin:0.3em 0}pre{background:#f6f6f6;padding:0.5em;
overflow-x:auto}"""


def _cell(v):
    if isinstance(v, float):
        return '%.4g' % v
    if isinstance(v, (list, tuple)):
        return '; '.join(_cell(x) for x in v)
    if isinstance(v, dict):
        return ', '.join('%s %s' % (k, _cell(x)) for k, x in v.items())
    return 'n/a' if v is None else str(v)


def _table(rows, head):
    out = ['<table><tr>%s</tr>' % ''.join('<th>%s</th>' % html.escape(h) for h in head)]
    for r in rows:
        out.append('<tr>%s</tr>' % ''.join('<td>%s</td>' % html.escape(_cell(c)) for c in r))
    out.append('</table>')
    return '\n'.join(out)


def _figure(name, run_dir):
    """
    Return a figure embedded in the page (PNG as base64), or a line saying it is missing.

    :param name: the figure's file, relative to ``run_dir`` or absolute.
    :param run_dir: the run folder.
    :returns: str (HTML).
    """
    path = name if os.path.isabs(name) else os.path.join(run_dir, name)
    base = os.path.basename(name)
    try:
        with open(path, 'rb') as f:
            data = base64.b64encode(f.read()).decode('ascii')
    except OSError as exc:
        return '<p>%s: missing (%s)</p>' % (html.escape(base), html.escape(str(exc)))
    return ('<figure><img alt="%s" src="data:image/png;base64,%s"><figcaption>%s'
            '</figcaption></figure>' % (html.escape(base), data, html.escape(base)))


def render(metrics, floors, passed, config_text='', title='Formation flight'):
    """
    Return the page for a run's metrics.

    :param metrics: the run's ``metrics.json`` content (``graph``, ``offline``, ``faults``,
        ``diagnostics``, ``figures``, ``run_dir``).
    :param floors: dict of floor name -> bound.
    :param passed: whether the floors were met.
    :param config_text: the configuration file's text.
    :param title: page title.
    :returns: str (HTML).
    """
    g, off = metrics.get('graph', {}), metrics.get('offline') or {}
    keys = list(g) + [k for k in off if k not in g]
    parts = ['<!DOCTYPE html>', '<html><head><meta charset="utf-8"><title>%s</title>'
             '<style>%s</style></head><body>' % (html.escape(title), STYLE),
             '<h1>%s</h1>' % html.escape(title),
             '<p>Run folder: <code>%s</code></p>' % html.escape(str(metrics.get('run_dir')))]
    verdict = 'PASS' if passed else 'FAIL'
    parts.append('<h2>Floors: <span class="%s">%s</span></h2>' % (verdict.lower(), verdict))
    parts.append(_table(sorted(floors.items()), ['floor', 'bound']))
    parts.append('<h2>Metrics</h2>')
    parts.append(_table([(k, g.get(k), off.get(k)) for k in keys],
                        ['metric', 'node graph', 'offline lock-step']))
    extra = [(k, metrics[k]) for k in ('samples', 'max_graph_vs_offline_position_m',
                                       'max_mujoco_vs_native_position_m',
                                       'max_graph_vs_offline_estimate_m', 'completed',
                                       'interrupted', 'bag_ends_s', 'discovery')
             if k in metrics]
    if extra:
        parts.append(_table(extra, ['', '']))
    if metrics.get('hosts'):
        parts.append('<h2>Hosts</h2>')
        parts.append(_table(sorted(metrics['hosts'].items()), ['node', 'host']))
    parts.append('<h2>Faults</h2>')
    faults = metrics.get('faults') or []
    parts.append(_table([(f.get('t_s'), f.get('node'), f.get('what')) for f in faults],
                        ['t (s)', 'node', 'what']) if faults else '<p>none</p>')
    diags = metrics.get('diagnostics') or []
    parts.append('<h2>Diagnostics (level changes)</h2>')
    parts.append(_table([(d.get('t_s'), d.get('node'), d.get('level'), d.get('what'))
                         for d in diags], ['t (s)', 'node', 'level', 'message'])
                 if diags else '<p>every node OK throughout</p>')
    if metrics.get('video'):
        name = html.escape(metrics['video'])
        parts.append('<h2>Video</h2><video controls width="640" src="%s"></video><p>%s: '
                     'the flight rendered by MuJoCo, the camera on the leader, the digraph '
                     'flown drawn between the vehicles</p>' % (name, name))
    elif metrics.get('video_unavailable'):
        parts.append('<h2>Video</h2><p>none: %s</p>' % html.escape(metrics['video_unavailable']))
    parts.append('<h2>Figures</h2>')
    parts += [_figure(name, metrics.get('run_dir') or '.')
              for name in metrics.get('figures') or []]
    if config_text:
        parts.append('<h2>Configuration</h2><pre>%s</pre>' % html.escape(config_text))
    parts.append('<h2>metrics.json</h2><pre>%s</pre>'
                 % html.escape(json.dumps(metrics, indent=1, default=str)))
    parts.append('</body></html>')
    return '\n'.join(parts)


def write_report(run_dir, metrics, floors, passed, config_path=None, title='Formation flight'):
    """
    Write ``report.html`` into ``run_dir``.

    :param run_dir: run folder.
    :param metrics: the run's metrics.
    :param floors: floor name -> bound.
    :param passed: floors met.
    :param config_path: configuration file to include, or None.
    :param title: page title.
    :returns: the page's path.
    """
    text = ''
    if config_path:
        try:
            with open(config_path) as f:
                text = f.read()
        except OSError:
            text = ''
    path = os.path.join(run_dir, 'report.html')
    with open(path, 'w') as f:
        f.write(render(metrics, floors, passed, text, title))
    return path

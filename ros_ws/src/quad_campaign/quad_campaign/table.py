"""
A campaign's results table: one row per run, its axis values and its metrics (no ROS).

Written as ``results.parquet`` (pyarrow) and ``results.csv``. A row holds what the run flew
and what it gave, never how long it took or where: the table of a campaign is the same, bit
for bit, whichever cluster ran it.
"""

import csv
import json
import math
import os

#: columns every row has, before the axes and the metrics
FIXED = ('run', 'status', 'error')


def rows(results, campaign, metric_names):
    """
    Return the table's rows.

    :param results: the runs' results in run order, each with its ``run`` index and axis
        ``values`` (:func:`quad_campaign.engine.run_runs`).
    :param campaign: :class:`quad_campaign.campaign.Campaign`.
    :param metric_names: the metric columns.
    :returns: list of dicts (axis values that are lists are JSON text; a run's ``detail``,
        what a runner keeps beside its metrics, is carried along but never written).
    """
    out = []
    for res in results:
        row = {'run': res['run'], 'status': res['status'], 'error': res.get('error')}
        for a in campaign.axes:
            v = res['values'][a.name]
            row[a.name] = json.dumps(v) if isinstance(v, (list, dict)) else v
        for m in metric_names:
            row[m] = res.get(m)
        if res.get('detail') is not None:
            row['detail'] = res['detail']
        out.append(row)
    return out


def columns(campaign, metric_names):
    """Return the table's column names, in order."""
    return list(FIXED) + [a.name for a in campaign.axes] + list(metric_names)


def write(table_rows, names, out_dir):
    """
    Write ``results.parquet`` and ``results.csv``.

    :param table_rows: :func:`rows`.
    :param names: :func:`columns`.
    :param out_dir: folder.
    :returns: (parquet path, csv path).
    """
    import pyarrow as pa
    import pyarrow.parquet as pq
    table = pa.Table.from_pylist([{k: r.get(k) for k in names} for r in table_rows])
    pq_path = os.path.join(out_dir, 'results.parquet')
    pq.write_table(table, pq_path)
    csv_path = os.path.join(out_dir, 'results.csv')
    with open(csv_path, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(names)
        for r in table_rows:
            w.writerow(['' if r.get(k) is None else _text(r.get(k)) for k in names])
    return pq_path, csv_path


def _text(v):
    return repr(v) if isinstance(v, float) and math.isfinite(v) else str(v)


def read(path):
    """
    Read a results table back (Parquet).

    :param path: ``results.parquet``.
    :returns: list of dicts.
    """
    import pyarrow.parquet as pq
    return pq.read_table(path).to_pylist()

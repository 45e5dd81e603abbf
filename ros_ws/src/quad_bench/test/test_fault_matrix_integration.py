"""The fault matrix's rows flown by its command (real processes, each flight in its own domain)."""

import json
import subprocess

import pyarrow.parquet as pq

import pytest

from quad_bringup.procs import executable_path

pytestmark = pytest.mark.integration


def test_fault_matrix_garbage_and_a_second_clock_change_nothing(tmp_path):
    """
    The fault matrix's garbage and second-clock rows: nothing crashes, nothing is lost.

    Slow: two 7 s formation flights (19 processes each), garbage and a second clock, each
    reported. The matrix is a campaign on Dask: its table holds one row per fault, in order.
    """
    out = tmp_path / 'matrix'
    r = subprocess.run([executable_path('quad_bench', 'fault_matrix'), '--rows',
                        'garbage,second clock', '--duration', '7', '--out', str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode in (0, 1), r.stdout[-3000:] + r.stderr[-3000:]
    assert '| garbage |' in r.stdout and '| second clock |' in r.stdout
    lines = json.loads((out / 'fault_matrix.json').read_text())
    table = pq.read_table(str(out / 'results.parquet')).to_pylist()
    assert [r['fault'] for r in table] == ['garbage', 'second clock'] == [
        ln['fault'] for ln in lines]
    for r, ln in zip(table, lines):
        assert r['status'] == 'ok' and r['rejected'] == ln['rejected'] > 0
        assert r['detected'] == ln['detected_after'] and r['completed'] == 'yes'
        # (each row's run folder: its bag, metrics and page)
        assert (out / 'runs' / ('run-%d' % r['run']) / ln['fault'].replace(' ', '_')
                / 'metrics.json').exists()
    for ln in lines:
        # nobody crashed or hung, every message was rejected and counted, none lost
        assert ln['completed'] and ln['faults'] == [], ln['faults']
        assert ln['rejected'] > 0 and ln['bag_lost'] == {}
        assert ln['detected_after'] is not None and ln['detected_after'].endswith('sim')
        # every agent the fault did not hit (the garbage row's own agent 3 is: README,
        # "Failure behaviour") is in formation at the end
        hit = {3} if ln['fault'] == 'garbage' else set()
        assert set(ln['in_formation_at_end']) >= {1, 2, 3, 4, 5} - hit, ln['in_formation_at_end']
    # another clock's ticks are rejected by every node stepped by /clock: the flight is the
    # offline run's (garbage on /leader/state can delay the leader's samples to a reader made
    # at a switch, a lock-step wait that changes the flight: README, "Failure behaviour")
    assert lines[1]['graph_vs_offline_m'] == 0.0
    garbage = {d['node'] for d in lines[0]['diagnostics'] if d['level'] == 'WARN'}
    assert {'sim3', 'controller3', 'estimator1'} <= garbage, garbage
    ticks = [d for d in lines[1]['diagnostics'] if 'rejected_ticks' in d['what']]
    clock = [d for d in lines[1]['diagnostics'] if 'other /clock publisher' in d['what']]
    assert ticks and clock

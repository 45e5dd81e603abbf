"""
Campaigns: the file's errors, the seeded expansion, and a small campaign on a Dask cluster.

The digraph campaign gives the numbers of today's digraph sweep (``offline.sh --sweep-graphs``)
for the same seed; a run that fails is a row with its error; an interrupted campaign resumes
from its cache; the table is the same bit for bit on another cluster.
"""

import os
import textwrap

import pytest

from quad_campaign.campaign import expand, load_campaign, with_axis_values
from quad_campaign.cli import main, run_campaign
from quad_campaign.report import bound_violations, wilson
from quad_campaign.runners import base_document
from quad_core.config import ConfigError

HERE = os.path.dirname(__file__)
SHIPPED = os.path.join(HERE, '..', 'campaigns')


def _write(tmp_path, text, name='c.yaml'):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return str(path)


@pytest.mark.parametrize('body, msg', [
    ('scenario: orbit\n', "'scenario' must be one of"),
    ('axes: [{name: a, key: estimator.alpha1, uniform: [5.0, 1.0]}]\n', 'low <= high'),
    ('axes: [{name: a, generator: nope}]\n', 'axes[0].generator'),
    ('axes: [{name: a, key: estimator.alpha1}]\n', 'exactly one of'),
    ('repeat: 0\n', "'repeat' must be an integer >= 1"),
    ('scenario: chapter2\nset: {lqr.q_pos: 3.0}\n', 'starts with sim_node.'),
    ('wat: 1\n', "unknown key 'wat'"),
    ('time_limit_s: 0\n', "'time_limit_s' must be a number > 0"),
    ('runner: cloud\n', "'runner' must be one of offline, graph"),
    ('runner: "nowhere_pkg.mod:fly"\n', "'runner': runner 'nowhere_pkg.mod:fly': no module"),
    ('runner: "os.path:nope"\n', 'needs a function'),
    ('scenario: chapter2\nrunner: graph\n', "'runner': graph flies formation campaigns"),
])
def test_a_bad_campaign_file_names_the_file_and_key(tmp_path, body, msg):
    path = _write(tmp_path, body)
    with pytest.raises(ConfigError) as e:
        load_campaign(path)
    assert path in str(e.value) and msg in str(e.value)


def test_the_runner_is_part_of_a_run_and_of_its_cache_key(tmp_path):
    """A graph run is not an offline run's cache entry: its spec names the runner."""
    runs = {}
    for runner in ('offline', 'graph'):
        c = load_campaign(_write(tmp_path, 'runner: %s\n' % runner, runner + '.yaml'))
        runs[runner], = expand(c, base_document(c))
    assert 'runner' not in runs['offline'].spec
    assert runs['graph'].spec['runner'] == 'graph'
    assert runs['graph'].key('v') != runs['offline'].key('v')


PLUGIN = '''
"""A campaign runner of another package (a test's)."""
CAMPAIGN_METRICS = {'agents': 'n', 'label': 'a word'}
CAMPAIGN_WORDS = ('label',)


def fly(doc, duration_s, deadline, run_dir):
    """Return the document's size, and a detail."""
    return {'agents': doc['n'] * duration_s, 'label': doc.get('label'),
            'detail': {'run_dir': run_dir}}
'''


def test_another_packages_runner_flies_the_runs_and_its_code_is_versioned(
        tmp_path, monkeypatch):
    """A ``module:function`` runner: its metrics, its detail beside the table, its code hash."""
    from quad_campaign import runners, table
    (tmp_path / 'campaign_plugin_for_test.py').write_text(PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    path = _write(tmp_path, '''
        runner: "campaign_plugin_for_test:fly"
        duration_s: 2.0
        axes: [{name: label, key: label, values: [a, b]}]
        ''')
    c = load_campaign(path)
    assert runners.metrics_of(c) == {'agents': 'n', 'label': 'a word'}
    assert runners.words_of(c) == ('label',)
    run_a, run_b = expand(c, base_document(c))
    res = runners.execute(run_b.spec, str(tmp_path / 'run-1'))
    assert res['status'] == 'ok' and res['label'] == 'b'
    assert res['agents'] == 2.0 * base_document(c)['n']
    assert res['detail'] == {'run_dir': str(tmp_path / 'run-1')}
    assert runners.code_version(c.runner) != runners.code_version()
    rows = table.rows([dict(res, run=1, values=run_b.values)], c, ['agents', 'label'])
    assert rows[0]['detail'] == res['detail']
    names = table.columns(c, ['agents', 'label'])
    table.write(rows, names, str(tmp_path))
    assert 'detail' not in (tmp_path / 'results.csv').read_text()
    assert 'detail' not in table.read(str(tmp_path / 'results.parquet'))[0]


def test_every_shipped_campaign_loads_and_expands():
    for name in sorted(os.listdir(SHIPPED)):
        c = load_campaign(os.path.join(SHIPPED, name))
        runs = expand(c, base_document(c))
        assert runs and [r.index for r in runs] == list(range(len(runs)))


def test_the_expansion_is_seeded_grids_multiply_and_draws_differ(tmp_path):
    path = _write(tmp_path, '''
        seed: 5
        repeat: 3
        set: {switching_period_s: 0.5}
        axes:
          - {name: info, key: leader.information, values: [thesis, extended]}
          - {name: alpha1, key: estimator.alpha1, uniform: [3.0, 8.0]}
        ''')
    c = load_campaign(path)
    a, b = expand(c, base_document(c)), expand(c, base_document(c))
    assert len(a) == 6 and [r.values for r in a] == [r.values for r in b]
    assert [r.values['info'] for r in a] == ['thesis'] * 3 + ['extended'] * 3
    assert len({r.values['alpha1'] for r in a}) == 6
    assert all(3.0 <= r.values['alpha1'] <= 8.0 for r in a)
    doc = a[4].spec['doc']
    assert doc['estimator']['alpha1'] == a[4].values['alpha1']
    assert doc['leader']['information'] == 'extended' and doc['switching_period_s'] == 0.5
    assert a[0].key('v') != a[1].key('v') and a[0].key('v') == b[0].key('v')


def test_a_command_replaces_an_axiss_values_and_keeps_the_others(tmp_path):
    path = _write(tmp_path, '''
        axes:
          - {name: info, key: leader.information, values: [thesis, extended]}
          - {name: period, key: switching_period_s, values: [0.5, 1.0]}
        ''')
    c = load_campaign(path)
    d = with_axis_values(c, {'period': (2.0,)}, duration_s=3.0)
    assert [a.spec for a in d.axes] == [['thesis', 'extended'], [2.0]]
    assert d.duration_s == 3.0 and [a.key for a in d.axes] == [a.key for a in c.axes]
    assert [r.values for r in expand(d, base_document(d))] == [
        {'info': 'thesis', 'period': 2.0}, {'info': 'extended', 'period': 2.0}]
    with pytest.raises(ConfigError, match="no axis periods .its axes: info, period"):
        with_axis_values(c, {'periods': [1.0]})


def test_a_run_that_fails_is_a_row_with_its_error_and_the_campaign_goes_on(tmp_path):
    """Slow: one 2 s offline formation flight on a local Dask cluster (the other fails)."""
    path = _write(tmp_path, '''
        name: broken
        duration_s: 2.0
        axes: [{name: n, key: n, values: [5, 3]}]
        metrics: [settle_s]
        ''')
    rows, out = run_campaign(path, str(tmp_path / 'out'), workers=1, progress=False)
    assert rows[0]['status'] == 'ok' and rows[0]['settle_s'] is not None
    assert rows[1]['status'] == 'error' and 'ConfigError' in rows[1]['error']
    assert rows[1]['settle_s'] is None
    assert main([path, '--out', out, '--resume', '--workers', '1']) == 3   # a run failed
    assert main([path, '--only', '0']) == 0


def test_a_run_past_its_time_limit_is_a_row_and_the_campaign_goes_on():
    """The deadline is checked every control period, in both offline runners."""
    from quad_campaign.runners import execute
    from quad_bringup.scenario import default_formation_file
    from quad_core.config import load_yaml
    formation = {'scenario': 'formation', 'doc': load_yaml(default_formation_file()),
                 'duration_s': 20.0}
    for spec in (formation, {'scenario': 'chapter2', 'doc': {}, 'duration_s': 60.0}):
        out = execute(dict(spec, time_limit_s=0.2))
        assert out['status'] == 'timeout', out
        assert 'TimeLimitExceeded' in out['error'] and 'past its time limit' in out['error']
        assert out['wall_s'] < 5.0
    ok = execute({'scenario': 'chapter2', 'doc': {}, 'duration_s': 0.5, 'time_limit_s': 60.0})
    assert ok['status'] == 'ok', ok


def test_a_time_limit_is_kept_in_each_run(tmp_path):
    path = _write(tmp_path, '''
        name: limited
        duration_s: 2.0
        time_limit_s: 30
        metrics: [settle_s]
        ''')
    c = load_campaign(path)
    assert all(r.spec['time_limit_s'] == 30.0 for r in expand(c, base_document(c)))


def test_wilson_interval_against_its_closed_form():
    lo, hi = wilson(8, 10)
    # (p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n), z = 1.96
    assert lo == pytest.approx(0.4902, abs=1e-4) and hi == pytest.approx(0.9433, abs=1e-4)
    assert wilson(0, 5)[0] == 0.0 and wilson(5, 5)[1] == 1.0 and wilson(0, 0) == (None, None)


def test_a_violated_bound_is_listed():
    rows = [{'run': 0, 'settle_s': 1.0, 'bound_s': 2.0}, {'run': 1, 'settle_s': 3.0,
                                                          'bound_s': 2.0},
            {'run': 2, 'settle_s': 9.0, 'bound_s': float('inf')}]
    assert [r['run'] for r in bound_violations(rows)] == [1]


def test_the_driver_makes_runs_only_as_the_window_takes_them(tmp_path, monkeypatch):
    """
    The driver's memory does not grow with the campaign.

    It makes a run (its document) only when the window of runs in flight has room, and keeps
    no run's document afterwards. Twenty 1 s Chapter 2 runs on a local cluster of one worker.
    """
    from quad_campaign import engine
    from quad_campaign.campaign import iter_runs, size
    c = load_campaign(_write(tmp_path, '''
        scenario: chapter2
        duration_s: 1.0
        repeat: 20
        axes: [{name: d1, key: sim_node.d1_bound_mps2, uniform: [0.0, 0.1]}]
        '''))
    made, ahead = [0], []

    def runs():
        for r in iter_runs(c, base_document(c)):
            made[0] += 1
            yield r
    store = engine._store

    def counting_store(out_dir, key, result):
        ahead.append(made[0] - (len(ahead) + 1))      # made, not yet finished
        store(out_dir, key, result)
    monkeypatch.setattr(engine, '_store', counting_store)
    results = engine.run_runs(runs(), str(tmp_path / 'out'), workers=1, progress=False,
                              total=size(c))
    assert size(c) == 20 and [r['run'] for r in results] == list(range(20))
    assert all(r['status'] == 'ok' and 'doc' not in r for r in results)
    assert len(ahead) == 20 and max(ahead) <= engine.IN_FLIGHT_PER_WORKER

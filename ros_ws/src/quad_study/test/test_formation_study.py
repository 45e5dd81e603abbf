"""The formation study: what it draws, how it judges, and one small flight."""

import numpy as np

from quad_study.formation_study import (FLIGHTS, draw_formations, fly, format_summary,
                                        run_study, summarize)
from quad_topology.graphs import check_graphs, depth


def test_the_draw_is_seeded_and_within_the_studys_ranges():
    docs = draw_formations(30, seed=7)
    assert docs == draw_formations(30, seed=7)
    assert docs != draw_formations(30, seed=8)
    chains = 0
    for d in docs:
        n = d['n']
        assert 3 <= n <= 16 and 2 <= len(d['graphs']) <= 4 and 'controller' not in d
        graphs, problems = check_graphs(d['graphs'], n, False)     # the leader reaches all
        assert not problems
        off = np.array(d['agents']['offsets_m'])
        assert off.shape == (n, 3) and np.all(np.linalg.norm(off, axis=1) <= 2.0 + 1e-9)
        err = np.array(d['initial_estimates']['position_m']) - \
            np.array(d['agents']['initial_position_m'])
        assert np.all(np.linalg.norm(err, axis=1) <= 5.0 + 1e-9)
        chains += max(depth(graphs[0])) == n
    assert 5 <= chains <= 20                # (a third of them have a chain through all)


def _rows(thesis, fit, extended, depth_=2):
    rows = []
    for flight, values in (('thesis', thesis), ('thesis_fit', fit), ('extended', extended)):
        for a, v in enumerate(values, start=1):
            rows.append({'formation': 0, 'flight': flight, 'agent': a, 'depth': depth_,
                         'formation_depth': depth_, 'rms_m': v, 'n': len(values),
                         'estimate_error_after_3s_m': 0.01})
    return rows


def test_the_floors_judge_each_agent_against_its_own_extended_flight():
    s = summarize(_rows([0.029, 0.015], [0.05, 0.01], [0.01, 0.002]))
    t, f = s['flights']['thesis'], s['flights']['thesis_fit']
    # agent 2: 0.015 > 2 * 0.002 + 0.01; agent 1: 0.029 <= 0.03
    assert t['agents_over_2x_extended_plus_1cm'] == 1 and not t['floors']['thesis_vs_extended']
    assert t['floors']['shallow_within_3cm']
    assert f['agents_over_2x_extended_plus_1cm'] == 1 and not f['floors']['shallow_within_3cm']
    s = summarize(_rows([0.02, 0.01], [0.02, 0.01], [0.01, 0.002], depth_=6))
    assert s['flights']['thesis']['floors'] == {'thesis_vs_extended': True,
                                                'shallow_within_3cm': False}  # (none shallow)
    assert 'floors thesis_vs_extended PASS' in format_summary(s)


def test_a_drawn_formation_flies_with_each_information():
    """Slow: three offline flights of 10 s of the smallest drawn formation."""
    doc = min(draw_formations(12, seed=3), key=lambda d: d['n'])
    rows = {f: fly(doc, f, duration_s=10.5) for f in FLIGHTS}
    for f, r in rows.items():
        assert len(r) == doc['n'] and all(np.isfinite(x['rms_m']) for x in r), f
    # (the flights differ: the file's information and derivative source reach the flight)
    assert len({tuple(round(x['rms_m'], 9) for x in r) for r in rows.values()}) == 3


def test_a_rate_reaches_the_flown_file_and_a_subset_is_judged_on_what_it_flew(monkeypatch):
    """``--rate`` sets the file's exchange rate; without the extended flight no ratio floor."""
    import quad_study.formation_study as study
    seen = []

    class Flown(Exception):
        pass

    def run(cfg, duration_s):
        seen.append(cfg.estimator_rate_hz)
        raise Flown()

    monkeypatch.setattr(study, 'run_formation', run)
    doc = draw_formations(1, seed=3)[0]
    for rate in (None, 200.0):
        try:
            fly(doc, 'thesis', 10.5, rate_hz=rate)
        except Flown:
            pass
    assert seen == [100.0, 200.0]
    rows = [r for r in _rows([0.029, 0.015], [0.05, 0.01], [0.01, 0.002])
            if r['flight'] == 'thesis']
    s = summarize(rows)
    assert list(s['flights']) == ['thesis']
    assert s['flights']['thesis']['floors'] == {'shallow_within_3cm': True}
    assert 'over 2x' not in format_summary(s)
    for bad in (['--rate', '0'], ['--flights', 'thesis,nope']):
        try:
            study.main(bad)
        except SystemExit as e:
            assert e.code == 2
        else:
            raise AssertionError(bad)


def test_the_study_through_the_campaign_engine_gives_the_rows_its_flights_give(tmp_path):
    """
    ``run_study`` on Dask: the rows of each formation's own flight, in order; cached.

    Slow: two 10.5 s offline flights on a local cluster of one worker.
    """
    rows = run_study(2, 3, duration_s=10.5, processes=1, progress=False, flights=['thesis'],
                     out_dir=str(tmp_path))
    docs = draw_formations(2, 3)
    want = [dict(r, formation=k) for k, d in enumerate(docs) for r in fly(d, 'thesis', 10.5)]
    assert rows == want
    assert (tmp_path / 'campaign' / 'results.parquet').exists()
    # (again in the same folder: nothing flies, the same rows)
    assert run_study(2, 3, duration_s=10.5, processes=1, progress=False,
                     flights=['thesis'], out_dir=str(tmp_path)) == rows

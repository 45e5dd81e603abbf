"""Chapter 3: scenario floors offline, Lyapunov checks, maps, one short graph run per core."""

import numpy as np
import pytest

from quad_bringup import maps
from quad_bringup.chapter3 import run_graph, run_offline
from quad_bringup.chapter3_report import (files_for, floors_pass, lyapunov, plot,
                                          plot_lyapunov, read_bag, summary, truth)
from quad_bringup.single import fly_offline


@pytest.mark.slow
def test_theorem_3_1_flight_converges_with_the_mass_unknown():
    a, _, _ = run_offline('robust_adaptive', 120.0)
    m, J = truth()
    s = summary(a, m, J)
    ok, checks = floors_pass('robust_adaptive', s)
    assert ok, checks
    assert s['position_error_after_120s_m'] < 0.05
    assert s['thrust_min_n'] > 0.0
    beta = a['inv_mass_est']
    assert np.all((beta >= 1.0 - 1e-12) & (beta <= 1.0 / 0.7 + 1e-12))   # m in [0.7, 1] kg
    assert abs(s['final_mass_estimate_kg'] - m) < 0.02
    assert np.all((a['inertia_est'] >= 0.03 - 1e-12) & (a['inertia_est'] <= 0.12 + 1e-12))


@pytest.mark.slow
def test_theorem_3_2_flight_keeps_its_bounds_at_every_step():
    a, _, _ = run_offline('saturated_robust_adaptive', 120.0)
    assert np.all(a['thrust'] > 0.0) and np.all(a['thrust'] <= 12.0)
    assert np.all(np.abs(a['torque']) <= 0.05)
    err = np.linalg.norm(a['p'] - a['pd'], axis=1)
    assert np.all(np.isfinite(err)) and err.max() < 1.0          # bounded
    assert err[-1] < 0.05
    qv = np.linalg.norm(a['q_err'][:, 1:], axis=1)
    assert qv[a['t'] >= 10.0].max() < 0.05                       # the thesis's 0.05 bound
    # f <= 12 N by the law's own bound (3.20), corrected: the guard clamp never acts
    assert not a['limits']['thrust_max'].any()
    # the auxiliary system (3.43)-(3.45) stays bounded and its quaternion a unit one
    assert np.all(np.isfinite(a['w_aux'])) and np.abs(a['w_aux']).max() < 1.0
    assert np.allclose(np.linalg.norm(a['q_aux'], axis=1), 1.0, atol=1e-9)


@pytest.mark.slow
def test_from_rest_both_theorems_converge_within_their_floors():
    m, J = truth()
    s1 = summary(run_offline('robust_adaptive', 120.0, start='rest')[0], m, J)
    assert floors_pass('robust_adaptive', s1, 'rest')[0]
    assert s1['position_error_after_120s_m'] < 0.05
    a2 = run_offline('saturated_robust_adaptive', 120.0, start='rest')[0]
    s2 = summary(a2, m, J)
    ok, checks = floors_pass('saturated_robust_adaptive', s2, 'rest')
    assert ok, checks
    assert np.all(a2['thrust'] > 0.0) and np.all(a2['thrust'] <= 12.0)
    assert np.all(np.abs(a2['torque']) <= 0.05)
    err = np.linalg.norm(a2['p'] - a2['pd'], axis=1)
    assert err[0] < err.max() and err[-1] < 1.0 and err[-1] < err.max() / 5   # it did move off
    assert s2['limit_active_s'].get('torque_saturation', 0.0) > 0.5             # and saturated


@pytest.mark.integration
@pytest.mark.parametrize('kind', ['robust_adaptive', 'saturated_robust_adaptive'])
def test_short_graph_run_equals_offline_and_reports(kind, tmp_path, domain_id):
    graph, rtf = run_graph(kind, 3.0, 0.0, str(tmp_path), domain_id, progress=False)
    assert rtf and rtf > 0.0
    assert len(graph['t']) == 301 and graph['t'][-1] == pytest.approx(3.0)
    off, _, _ = run_offline(kind, 3.0)
    assert np.abs(graph['p'] - off['p']).max() < 1e-9
    assert np.abs(graph['q_err'] - off['q_err']).max() < 1e-9
    assert np.abs(graph['inv_mass_est'] - off['inv_mass_est']).max() < 1e-12
    again = read_bag(str(tmp_path / 'bag'))
    names = plot(again, off, kind, str(tmp_path))
    assert len(names) == 4 and all((tmp_path / n).stat().st_size > 10000 for n in names)
    log = (tmp_path / 'logs' / 'controller.log').read_text()
    assert 'controller %s' % kind in log


@pytest.mark.slow
@pytest.mark.parametrize('kind', ['robust_adaptive', 'saturated_robust_adaptive'])
def test_lyapunov_function_does_not_grow_after_the_transient(kind, tmp_path):
    """V3 / V5 along the 120 s flight: non-increasing after 5 s within a 2 % ultimate band."""
    log, _, _ = fly_offline('chapter3', 120.0, {'controller_node': {'controller': kind}},
                            files_for('flying'))
    parts = lyapunov(log, kind)
    V = parts.sum(axis=1)
    t = log['t']
    k5 = int(np.searchsorted(t, 5.0))
    tail_max = np.maximum.accumulate(V[::-1])[::-1]          # max over [t, 120]
    assert np.all(tail_max[k5:] <= V[k5:] * 1.02 + 1e-9)
    assert V[0] > V[k5] > 0.0
    track = parts[:, 0]
    assert track[-1] < track[k5] / 1.5                        # the tracking part decays
    assert plot_lyapunov(t, parts, kind, str(tmp_path)).startswith('lyapunov_V')


@pytest.mark.slow
def test_convergence_maps_classify_and_cache(tmp_path):
    rows = maps.run_maps(2, 12.0, str(tmp_path), processes=2, progress=False)
    assert len(rows) == 3 * 4 and {r['class'] for r in rows} <= set(maps.CLASSES)
    again = maps.run_maps(2, 12.0, str(tmp_path), processes=2, progress=False)
    assert again == rows                                       # from the cache
    origin = [r for r in rows if r['position_error_m'] == 0.0 and r['attitude_error_deg'] == 0]
    assert all(r['class'] != 'diverged' for r in origin)
    assert maps.classify([0, 5, 10, 20], [1.0, 0.5, 0.2, 0.01]) == 'converged'
    assert maps.classify([0, 5, 10, 20], [1.0, 0.5, 0.2, 0.5]) == 'bounded'
    assert maps.classify([0, 5, 10, 20], [1.0, 2.0, 3.0, 50.0]) == 'diverged'
    assert maps.classify([0, 5], [1.0, float('nan')]) == 'diverged'
    maps.plot_maps(rows, str(tmp_path / 'maps.png'))
    assert 'robust_adaptive' in maps.format_maps(rows)

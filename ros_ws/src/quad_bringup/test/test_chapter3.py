"""Chapter 3: scenario floors offline, Lyapunov checks, one short graph run per core."""

from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from quad_bringup.chapter3 import run_graph, run_offline
from quad_bringup.chapter3_scenario import scenario_for
from quad_bringup.single import fly_offline
from quad_analysis.chapter3_report import arrays_from_offline, plot, plot_lyapunov, read_bag
from quad_bringup.chapter3_scenario import floors_pass, lyapunov, scenario_summary, truth

KINDS = ('robust_adaptive', 'saturated_robust_adaptive')
#: the tests that read the flights run on one pytest-xdist worker, so they are flown once
ON_THE_FLIGHTS = pytest.mark.xdist_group('chapter3_flights')


@pytest.fixture(scope='module')
def flights():
    """
    Fly the four 120 s offline flights the slow tests read: (kind, start) -> raw log.

    Slow by nature (120 s of a Chapter 3 core at 100 Hz, about 30 s of one core each): each is
    flown once for every test that reads it, two at a time.
    """
    keys = [(k, s) for s in ('flying', 'rest') for k in KINDS]
    with ProcessPoolExecutor(2) as pool:
        logs = list(pool.map(_fly_raw, keys))
    return dict(zip(keys, logs))


def _fly_raw(key):
    kind, start = key
    return fly_offline(scenario_for(kind, start), 120.0)[0]


@pytest.mark.slow
@ON_THE_FLIGHTS
def test_theorem_3_1_flight_converges_with_the_mass_unknown(flights):
    """
    Theorem 3.1's 120 s flight ends below 5 cm with the mass unknown in [0.7, 1] kg.

    Slow: the first to read the flights fixture, which flies the four 120 s Chapter 3 flights
    (two at a time).
    """
    a = arrays_from_offline(flights['robust_adaptive', 'flying'])
    m, J = truth()
    s = scenario_summary(a)
    ok, checks = floors_pass('robust_adaptive', s)
    assert ok, checks
    assert s['position_error_after_120s_m'] < 0.05
    assert s['thrust_min_n'] > 0.0
    beta = a['inv_mass_est']
    assert np.all((beta >= 1.0 - 1e-12) & (beta <= 1.0 / 0.7 + 1e-12))   # m in [0.7, 1] kg
    assert abs(s['final_mass_estimate_kg'] - m) < 0.02
    assert np.all((a['inertia_est'] >= 0.03 - 1e-12) & (a['inertia_est'] <= 0.12 + 1e-12))


@pytest.mark.slow
@ON_THE_FLIGHTS
def test_theorem_3_2_flight_converges_with_its_limits_held_at_every_step(flights):
    a = arrays_from_offline(flights['saturated_robust_adaptive', 'flying'])
    # the scenario's PASS is the theorem's promise: tracking converges (below 5 cm by 120 s,
    # q~ within the thesis's 0.05 after 10 s) with the limits held, not only the limits
    ok, checks = floors_pass('saturated_robust_adaptive', scenario_summary(a))
    assert ok and set(checks) >= {'position_error_after_120s_m', 'q_err_vector_max_after_10s'}, \
        checks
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
@ON_THE_FLIGHTS
def test_from_rest_theorem_3_1_converges_and_theorem_3_2_closes_in_within_its_limits(flights):
    """
    From rest: Theorem 3.1 ends below 5 cm; Theorem 3.2 closes in within its limits.

    Theorem 3.2, its torque saturated, does not converge in 120 s but closes in (6.1 m at the
    peak, 3.1 m at 20 s, 1.6 m at 60 s, 0.53 m at 120 s, measured) with both limits held at
    every step: within 1 m by 120 s, and falling.
    """
    m, J = truth()
    s1 = scenario_summary(arrays_from_offline(flights['robust_adaptive', 'rest']))
    assert floors_pass('robust_adaptive', s1, 'rest')[0]
    assert s1['position_error_after_120s_m'] < 0.05
    a2 = arrays_from_offline(flights['saturated_robust_adaptive', 'rest'])
    s2 = scenario_summary(a2)
    ok, checks = floors_pass('saturated_robust_adaptive', s2, 'rest')
    assert ok, checks
    assert np.all(a2['thrust'] > 0.0) and np.all(a2['thrust'] <= 12.0)
    assert np.all(np.abs(a2['torque']) <= 0.05)
    err = np.linalg.norm(a2['p'] - a2['pd'], axis=1)
    assert err[0] < err.max() and err[-1] < 1.0 and err[-1] < err.max() / 5   # it did move off
    assert s2['position_error_at_120s_m'] < s2['position_error_at_60s_m'] \
        < s2['position_error_at_20s_m']                                          # and closes in
    assert s2['limit_active_s'].get('torque_saturation', 0.0) > 0.5             # and saturated


@pytest.mark.integration
@pytest.mark.parametrize('kind', KINDS)
def test_short_graph_run_equals_offline_and_reports(kind, tmp_path, domain_id):
    """
    A 3 s Chapter 3 graph run equals the offline run and reports.

    Slow: a graph of four processes, its bag and the offline run.
    """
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


#: the band the tracking part of V3 / V5 may rise by once the transient is over: the floor on
#: delta(t) and the disturbances (D1 = D2 = 0.05) keep it from reaching 0 (measured: rises of
#: at most 1.8e-5 for Theorem 3.1 and 4.7e-5 for Theorem 3.2 after 5 s)
ULTIMATE_BAND = 1e-4


@pytest.mark.slow
@ON_THE_FLIGHTS
@pytest.mark.parametrize('kind', KINDS)
def test_lyapunov_tracking_part_decays_into_its_band_and_the_estimates_stay_bounded(
        kind, flights, tmp_path):
    """
    V3 / V5 along the 120 s flight, the tracking part apart from the estimate terms.

    The tracking part (V1 + 2 (1 - eta~) + the body-rate term) is what the theorems drive
    down: after the 5 s transient it never rises by more than :data:`ULTIMATE_BAND` above any
    earlier value, and by 120 s it is below a twentieth of its value at 5 s. The estimate
    terms (inertia, and for Theorem 3.2 Pi) only have to stay bounded.
    """
    log = flights[kind, 'flying']
    parts = lyapunov(log, kind)
    t = log['t']
    track, est = parts[:, 0], parts[:, 1]
    k5 = int(np.searchsorted(t, 5.0))
    tail_max = np.maximum.accumulate(track[::-1])[::-1]          # max over [t, 120]
    rise = (tail_max[k5:] - track[k5:]).max()
    assert rise <= ULTIMATE_BAND, rise
    assert track[0] > track[k5] > 20.0 * track[-1] > 0.0, (track[0], track[k5], track[-1])
    assert np.all(np.isfinite(est)) and est.max() <= 2.0 * est[0]
    assert plot_lyapunov(t, parts, kind, str(tmp_path)).startswith('lyapunov_V')

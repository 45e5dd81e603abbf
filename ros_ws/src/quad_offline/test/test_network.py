"""Sliding-mode estimator networks on switching digraphs: finite time, the bound, failure below."""

import math
import os

import numpy as np
import pytest
import yaml

from quad_core.trajectories import make_trajectory
from quad_estimator.params import GAIN_NAMES
from quad_estimator.smc import finite_time_bound, network_bound
from quad_offline.lockstep import convergence_time, run_network
from quad_topology.formation_config import load_formation

CONFIG = os.path.join(os.path.dirname(__file__), '..', '..', 'quad_topology', 'config',
                      'formation.yaml')
LEADER = make_trajectory('formation_leader')
XI = 4.0   # max over components of |p0''| for the thesis leader


def _cfg():
    with open(CONFIG) as f:
        return yaml.safe_load(f)


def _pos(t):
    s = LEADER.sample(t)
    return s.p, s.v


def _yaw(t):
    s = LEADER.sample(t)
    return [s.psi], [s.psi_d1]


def test_direct_links_converge_within_computed_bound():
    cfg = _cfg()
    n = cfg['n']
    star = np.zeros((n, n + 1))
    star[:, 0] = 1.0
    x0 = np.array(cfg['initial_estimates']['position_m'], dtype=float)
    y0 = np.zeros((n, 3))
    a, b = 5.0, 10.0
    log = run_network([star], 1.0, _pos, x0, y0, a, b, 1e-3, 4.0)
    t_conv = convergence_time(log, 0.02)
    p0, v0 = _pos(0.0)
    for i in range(n):
        bound = finite_time_bound(x0[i] - p0, y0[i] - v0, a, b, XI)
        assert t_conv[i] <= bound + 1e-3, (i, t_conv[i], bound)
    assert np.all(t_conv < 4.0)


def test_switching_pair_converges_by_three_seconds():
    cfg = _cfg()
    e = cfg['estimator']
    x0 = np.array(cfg['initial_estimates']['position_m'], dtype=float)
    log = run_network(cfg['graphs'], cfg['switching_period_s'], _pos, x0, np.zeros((5, 3)),
                      e['alpha1'], e['beta1'], 1.0 / (e['rate_hz'] * e['substeps_n']), 6.0)
    assert set(log['graph']) == {0, 1}
    err = np.linalg.norm(log['x'] - log['x0'][:, None, :], axis=2)
    at3 = err[log['t'] >= 3.0]
    assert at3.max() < 0.05
    yaw0 = np.array(cfg['initial_estimates']['yaw_rad'])[:, None]
    ylog = run_network(cfg['graphs'], cfg['switching_period_s'], _yaw, yaw0, np.zeros((5, 1)),
                       e['alpha2'], e['beta2'], 1.0 / (e['rate_hz'] * e['substeps_n']), 6.0)
    yerr = np.abs(ylog['x'] - ylog['x0'][:, None, :])[ylog['t'] >= 3.0]
    assert yerr.max() < 0.02


def test_fixed_chain_converges_in_finite_time():
    cfg = _cfg()
    x0 = np.array(cfg['initial_estimates']['position_m'], dtype=float)
    log = run_network([cfg['graphs'][0]], 1.0, _pos, x0, np.zeros((5, 3)), 5.0, 10.0, 1e-3, 6.0)
    t_conv = convergence_time(log, 0.02)
    assert np.all(np.isfinite(t_conv)) and t_conv.max() < 5.0


def test_beta_below_acceleration_bound_does_not_converge():
    n = 1
    g = np.zeros((n, n + 1))
    g[0, 0] = 1.0
    log = run_network([g], 1.0, _pos, np.zeros((1, 3)), np.zeros((1, 3)), 5.0, 2.0, 1e-3, 10.0)
    verr = np.abs(log['y'] - log['y0'][:, None, :]).max(axis=2)[log['t'] > 5.0]
    assert verr.max() > 0.5
    assert math.isinf(finite_time_bound([1.0], [1.0], 5.0, 2.0, XI))


def test_network_bound_is_met_and_tight_when_the_leader_accelerates_at_its_bound():
    """
    The bound where it is attained: the leader accelerates at -xi against every rate error.

    On the default switching pair, every rate estimate starts V0 above the leader's and the
    leader's rate falls at xi, so the agents that hear the leader close the gap at exactly
    beta1 - xi: the rate errors must vanish by t1 = V0 / (beta1 - xi) (4.9), and not before
    95 % of it (a t1 too large, or computed with beta1 + xi, fails one side); the positions
    settle by the bound T and no sooner than the fastest possible, X0 / (alpha1 + V0).
    """
    cfg = load_formation(CONFIG, gain_names=GAIN_NAMES)
    a, b = cfg.gains['alpha1'], cfg.gains['beta1']
    v_0, x_0 = 2.0, 3.0

    def leader(t):
        return np.full(3, -0.5 * XI * t * t), np.full(3, -XI * t)
    x0, y0 = np.full((5, 3), x_0), np.full((5, 3), v_0)
    dt = 1e-3
    log = run_network(cfg.graphs, cfg.period_s, leader, x0, y0, a, b, dt, 6.0)
    t1 = v_0 / (b - XI)
    bound = network_bound(x0 - leader(0.0)[0], y0 - leader(0.0)[1], a, b, XI)
    assert bound == pytest.approx(t1 + (x_0 + v_0 * t1) / a)

    def settle(err, tol):
        late = np.nonzero(err > tol)[0]
        return log['t'][late[-1] + 1] if len(late) else 0.0
    # (the chattering band of a sign() estimator with an Euler step: (beta1 + xi) dt per hop)
    t_rate = settle(np.abs(log['y'] - log['y0'][:, None, :]).max(axis=(1, 2)), 0.05)
    assert 0.95 * t1 <= t_rate <= t1 + 0.02, (t_rate, t1)
    t_pos = settle(np.abs(log['x'] - log['x0'][:, None, :]).max(axis=(1, 2)), 0.05)
    assert x_0 / (a + v_0) <= t_pos <= bound, (t_pos, bound)
    # below the bound's assumption (beta1 <= xi) there is none
    assert network_bound(x0, y0, a, XI, XI) == float('inf')

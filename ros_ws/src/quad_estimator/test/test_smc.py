"""
The leader estimator core: the leader's bound and the feed-forward channels.

Networks of estimators on switching digraphs are tested in quad_offline, which runs them.
"""


import os

import numpy as np
import pytest

from quad_core import kernels
from quad_core.msgs import reference_sample, reference_values
from quad_core.trajectories import make_trajectory
from quad_estimator import smc
from quad_estimator.smc import EstimatorGains, LeaderEstimator

LEADER = make_trajectory('formation_leader')
XI = 4.0   # max over components of |p0''| for the thesis leader


def test_leader_acceleration_bound():
    acc = np.array([LEADER.sample(t).a for t in np.linspace(0, 20, 4001)])
    assert np.abs(acc).max() == pytest.approx(XI, rel=1e-3)


def test_leader_estimator_feed_forward_channels_converge():
    e = LeaderEstimator([1.0, -2.0, 0.5], 0.3, EstimatorGains(), information='extended')
    dt = 0.01
    for k in range(400):
        e.step(dt, 10, [(1.0, LEADER.sample(k * dt))])
    ref = LEADER.sample(400 * dt)
    got = e.estimate()
    assert np.abs(got.p - ref.p).max() < 0.01
    assert np.abs(got.v - ref.v).max() < 0.02
    assert np.abs(got.a - ref.a).max() < 0.05
    assert np.abs(got.j - ref.j).max() < 0.1
    # the snap is held over each 10 ms exchange period (|snap'| <= 32): a lag of <= 0.32
    assert np.abs(got.s - ref.s).max() < 0.4
    assert abs(got.psi - ref.psi) < 0.01
    with pytest.raises(ValueError, match='beta_snap'):
        LeaderEstimator([0, 0, 0], 0.0, EstimatorGains(beta_snap=0.0))


def test_thesis_kernel_is_built_and_equals_its_interpreted_source_to_the_bit():
    """The compiled kernel and the same file interpreted give the same estimate, bit for bit."""
    compiled = kernels.load('quad_estimator.smc_kernel', 'compiled')
    source = kernels.load('quad_estimator.smc_kernel', 'python')
    assert compiled.COMPILED or os.environ.get(kernels.ENV) == 'python', \
        'the kernel quad_estimator.smc_kernel was not compiled (colcon build, with Cython)'
    assert not source.COMPILED
    rng = np.random.default_rng(3)
    traj = make_trajectory('formation_leader')
    gains = EstimatorGains(alpha1=3.0, beta1=6.0, alpha2=2.0, beta2=0.5)
    for trial in range(300):
        est = LeaderEstimator(rng.normal(size=3), 0.3, gains, information='thesis')
        for k in range(20):
            t = 0.01 * (20 * trial + k)
            nb = [(float(rng.integers(0, 3)), traj.sample(t + 0.01 * j))
                  for j in range(int(rng.integers(0, 4)))]
            e = est.estimate()
            if nb and k % 5 == 0:           # (disagreements of exactly 0: sgn 0)
                e.p[0], e.v[1], e.psi = nb[0][1].p[0], nb[0][1].v[1], nb[0][1].psi
            flat = [x for w, r in nb
                    for x in (w, *r.p, *r.v, *r.a, r.psi, r.psi_d1, r.psi_d2)]
            args = (flat, *e.p, *e.v, e.psi, e.psi_d1, 0.001, 10, 3.0, 0.006, 2.0, 0.0005)
            out = compiled.step(*args)
            assert out == source.step(*args)
            est.est = e
            est._step_thesis(0.01, 10, [(w, reference_values(r)) for w, r in nb])
            got = est.estimate()
            assert (*got.p, *got.v, got.psi, got.psi_d1) == out
    for kernel in (compiled, source):
        with pytest.raises(ValueError, match='13 floats per neighbour'):
            kernel.step([1.0] * 12, *([0.0] * 8), 0.001, 10, 3.0, 0.006, 2.0, 0.0005)


def _thesis_sample(t):
    """Return the leader's sample of time ``t`` with what the thesis's information carries."""
    s = LEADER.sample(t)
    z = np.zeros(3)
    return smc.RefSample(s.p, s.v, z, z, z, s.psi, s.psi_d1, 0.0)


def test_an_older_sample_enters_its_rate_at_its_own_time_and_is_extrapolated():
    def make():
        return LeaderEstimator([0.5, 0.0, 0.0], 0.0, EstimatorGains(), information='thesis',
                               neighbour_rate_tau_s=0.02)
    dt = 0.01
    a, b, c = make(), make(), make()
    for k in range(50):
        t = k * dt
        a.step(dt, 10, [(1.0, _thesis_sample(t))], ids=[0], t=t)
        b.step(dt, 10, [(1.0, _thesis_sample(t))], ids=[0], t=t, stamps=[t])
        # c gets every other sample one period late (a neighbour that has not delivered yet)
        late = k % 2 == 1
        s = t - dt if late else t
        c.step(dt, 10, [(1.0, _thesis_sample(s))], ids=[0], t=t, stamps=[s])
        assert np.array_equal(a.estimate().p, b.estimate().p)   # stamps at t: the same
    # the late samples' rates were taken at their own times: the acceleration estimate is
    # the leader's, not twice it every other period, and c tracks as closely as a
    acc = LEADER.sample(49 * dt).a
    assert np.abs(c.rates[0].a - acc).max() < 0.1 * np.abs(acc).max() + 0.05
    ref = LEADER.sample(50 * dt)
    assert np.abs(c.estimate().p - ref.p).max() < 2 * np.abs(a.estimate().p - ref.p).max() + 0.01


def _random_sample(rng):
    return smc.RefSample(*(rng.normal(size=(5, 3)) * 10.0 ** rng.integers(-3, 3, size=(5, 1))),
                         *rng.normal(size=3))


def test_the_values_forms_equal_the_array_forms_to_the_bit():
    """
    The values forms of the extrapolation and the rate filter equal their array forms.

    :func:`predict_values` and :meth:`NeighbourRate.update_values` on floats against the
    array arithmetic of :func:`predict` and of the rate filter (written out below as numpy
    did it), on random samples, to the bit.
    """
    rng = np.random.default_rng(11)
    for _ in range(2000):
        r = _random_sample(rng)
        tau = float(rng.uniform(-0.05, 0.05))
        got = reference_sample(smc.predict_values(reference_values(r), tau))
        want = smc.predict(r, tau)
        for f in ('p', 'v', 'a', 'j', 's'):
            assert np.array_equal(getattr(got, f), getattr(want, f)), f
        assert (got.psi, got.psi_d1, got.psi_d2) == (want.psi, want.psi_d1, want.psi_d2)
    for tau_s in (0.0, 0.02):
        rate = smc.NeighbourRate(tau_s)
        prev = a = None
        w2 = 0.0
        t = 0.0
        for k in range(300):
            t += 0.01 if k % 7 else 0.0         # (a repeated stamp: no new rate)
            r = _random_sample(rng)
            got = rate.update_values(t, reference_values(r))
            if prev is not None and t > prev[0]:
                dt = t - prev[0]
                new_a, new_w2 = (r.v - prev[1]) / dt, (r.psi_d1 - prev[2]) / dt
                if a is not None and tau_s > 0.0:
                    gain = dt / (tau_s + dt)
                    new_a, new_w2 = a + gain * (new_a - a), w2 + gain * (new_w2 - w2)
                a, w2 = new_a, float(new_w2)
            if prev is None or t > prev[0]:
                prev = (t, r.v.copy(), float(r.psi_d1))
            want = reference_values(smc.RefSample(
                r.p, r.v, np.zeros(3) if a is None else a, np.zeros(3), np.zeros(3), r.psi,
                r.psi_d1, 0.0 if a is None else w2))
            assert got == want, k

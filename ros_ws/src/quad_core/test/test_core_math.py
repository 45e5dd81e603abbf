"""Rotation conventions, jets and trajectories against scipy and finite differences."""

import math

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from quad_core import jets
from quad_core.rotations import (cross3, euler_rate_matrix, euler_to_rot, quat_mul, quat_to_rot,
                                 rot_to_euler, rot_to_quat, skew, wrap_angle)
from quad_core.trajectories import TRAJECTORIES, make_trajectory

RNG = np.random.default_rng(1)
ANGLES = [RNG.uniform([-1.5, -1.4, -3.1], [1.5, 1.4, 3.1]) for _ in range(20)]


@pytest.mark.parametrize('ang', ANGLES)
def test_euler_matches_scipy_zyx(ang):
    phi, theta, psi = ang
    R = euler_to_rot(phi, theta, psi)
    ref = Rotation.from_euler('ZYX', [psi, theta, phi]).as_matrix()
    assert np.allclose(R, ref, atol=1e-12)
    # SPEC correction 1: entry (2,1) is cos(theta) sin(psi)
    assert R[1, 0] == pytest.approx(math.cos(theta) * math.sin(psi))
    assert np.allclose(rot_to_euler(R), ang, atol=1e-10)


@pytest.mark.parametrize('ang', ANGLES)
def test_quaternion_matches_scipy(ang):
    r = Rotation.from_euler('ZYX', ang[::-1])
    x, y, z, w = r.as_quat()
    q = np.array([w, x, y, z])
    assert np.allclose(quat_to_rot(q), r.as_matrix(), atol=1e-12)
    q2 = rot_to_quat(r.as_matrix())
    assert np.allclose(q2, q if w >= 0 else -q, atol=1e-12)
    # continuity: the sign follows the previous quaternion
    assert np.allclose(rot_to_quat(r.as_matrix(), prev=-q), -q, atol=1e-12)


def test_thesis_quaternion_formula_and_product():
    q = np.array([0.8, 0.1, -0.4, 0.2])
    q /= np.linalg.norm(q)
    eta, eps = q[0], q[1:]
    R = np.eye(3) + 2 * eta * skew(eps) + 2 * skew(eps) @ skew(eps)
    assert np.allclose(R, quat_to_rot(q))
    p = np.array([0.3, -0.5, 0.1, 0.8])
    p /= np.linalg.norm(p)
    assert np.allclose(quat_to_rot(quat_mul(q, p)), quat_to_rot(q) @ quat_to_rot(p))


def test_skew_is_cross_product():
    a, b = RNG.normal(size=3), RNG.normal(size=3)
    assert np.allclose(skew(a) @ b, np.cross(a, b))
    assert np.allclose(skew(a).T, -skew(a))


@pytest.mark.parametrize('ang', ANGLES[:8])
def test_euler_rate_matrix(ang):
    w = RNG.normal(size=3)
    R = euler_to_rot(*ang)
    h = 1e-6
    d = (rot_to_euler(R @ expm(skew(w) * h)) - rot_to_euler(R @ expm(-skew(w) * h))) / (2 * h)
    d[2] = wrap_angle(d[2] * 2 * h) / (2 * h)
    assert np.allclose(euler_rate_matrix(ang[0], ang[1]) @ w, d, atol=1e-6)


def _fd(f, t, h=1e-4):
    return (f(t + h) - f(t - h)) / (2 * h), (f(t + h) - 2 * f(t) + f(t - h)) / h ** 2


@pytest.mark.parametrize('fn', [
    lambda t: jets.atan2(jets.sin(t) + 2.0, t * t + 1.0),
    lambda t: jets.asin(0.5 * jets.sin(t) / jets.sqrt(t * t + 1.0)),
    lambda t: jets.tan(0.3 * t) * jets.cos(t) - 1.0 / (t + 3.0),
])
def test_jets_match_finite_differences(fn):
    for t0 in (-0.7, 0.2, 1.3):
        j = fn(jets.Jet(t0, 1.0, 0.0))
        d1, d2 = _fd(lambda t: fn(jets.Jet(t)).v, t0)
        assert j.d1 == pytest.approx(d1, rel=1e-6, abs=1e-7)
        assert j.d2 == pytest.approx(d2, rel=1e-4, abs=1e-4)


@pytest.mark.parametrize('name', sorted(TRAJECTORIES))
def test_trajectory_derivatives(name):
    tr = make_trajectory(name)
    h = 1e-3
    for t in (0.5, 7.0, 33.0):
        s, sp, sm = tr.sample(t), tr.sample(t + h), tr.sample(t - h)
        for lo, hi in (('p', 'v'), ('v', 'a'), ('a', 'j'), ('j', 's')):
            fd = (getattr(sp, lo) - getattr(sm, lo)) / (2 * h)
            assert np.allclose(getattr(s, hi), fd, atol=1e-5)
        assert s.psi_d1 == pytest.approx((sp.psi - sm.psi) / (2 * h), abs=1e-6)
        assert s.psi_d2 == pytest.approx((sp.psi_d1 - sm.psi_d1) / (2 * h), abs=1e-6)


def test_chapter2_trajectory_values():
    s = make_trajectory('chapter2').sample(0.0)
    assert np.allclose(s.p, [0.0, 0.0, 1.0])
    assert np.allclose(s.v, [0.0, 10 * math.pi / 180, 1.8])
    with pytest.raises(ValueError, match='known'):
        make_trajectory('nope')


def test_cross3_equals_numpy_cross_to_the_bit():
    rng = np.random.default_rng(11)
    for _ in range(1000):
        a, b = rng.normal(size=3) * 10.0 ** rng.integers(-5, 5), rng.normal(size=3)
        assert np.array_equal(cross3(a, b), np.cross(a, b))


def test_jets_compiled_equal_their_interpreted_source_to_the_bit():
    """Every jet operation and function, compiled and interpreted: the same three floats."""
    from quad_core import kernels
    c, p = kernels.load('quad_core.jets', 'compiled'), kernels.load('quad_core.jets', 'python')
    assert not p.COMPILED
    rng = np.random.default_rng(4)
    for _ in range(500):
        x, y, z = rng.normal(size=3), rng.normal(size=3), rng.uniform(0.2, 2.0, 3)
        out = []
        for m in (c, p):
            a, b, w = m.Jet(*x), m.Jet(*y), m.Jet(*z)
            rs = [a + b, a - b, a * b, a / w, 2.0 + a, 2.0 - a, 2.0 * a, 2.0 / w, -a, a + 1.5,
                  m.sin(a), m.cos(a), m.tan(0.3 * a), m.sqrt(w), m.asin(0.3 * m.sin(a)),
                  m.atan2(a, w), m.atan2(a, 2.0), a.apply(0.1, 0.2, 0.3)]
            out.append([(r.v, r.d1, r.d2) for r in rs])
        assert out[0] == out[1]


def test_the_wire_kernel_compiled_equals_numpy_to_the_bit():
    """
    The odometry's conversion and numpy's BLAS through the pointers: numpy's numbers.

    The compiled kernel finds numpy's own BLAS functions (quad_core.blas) and calls them on C
    doubles; the interpreted source is the numpy code. Both on random quaternions (not quite
    unit, as read off a wire) and velocities: the same seven floats, the same body velocity
    (``R^T v`` in numpy); the rotation matrix's entries the thesis's formula.
    """
    import os

    from quad_core import kernels
    blas = kernels.load('quad_core.blas', 'compiled')
    c = kernels.load('quad_core.wire_kernel', 'compiled')
    p = kernels.load('quad_core.wire_kernel', 'python')
    assert not p.COMPILED
    if os.environ.get(kernels.ENV) != 'python':
        assert c.COMPILED and blas.COMPILED, 'quad_core.wire_kernel, quad_core.blas not built'
        assert blas.READY and blas.agrees(seed=3, trials=2000), \
            "numpy's ILP64 BLAS functions not found, or not numpy's products"
    rng = np.random.default_rng(5)
    for _ in range(3000):
        q = rng.normal(size=4)
        q = q / np.linalg.norm(q) * (1.0 + 1e-4 * rng.normal())
        v = rng.normal(size=3) * 10.0 ** rng.integers(-3, 2)
        args = q.tolist() + v.tolist()
        got, want = c.attitude_and_velocity(*args), p.attitude_and_velocity(*args)
        assert got == want and all(isinstance(e, float) for e in got)
        w, x, y, z = q.tolist()
        body = c.body_velocity(w, x, y, z, *v.tolist())
        assert body == p.body_velocity(w, x, y, z, *v.tolist()) == tuple(
            (quat_to_rot(q).T @ v).tolist())
        assert c.rotation(w, x, y, z) == p.rotation(w, x, y, z) == (
            1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y))

"""
The thesis's information pattern (docs/theory.md, correction 16), checked on the flight.

With ``information: thesis`` a follower may use only the leader's position, velocity, yaw and
yaw rate. The leader is made to offer its acceleration, jerk, snap and yaw acceleration anyway
(the offline twin's leader sample left whole): the estimates and the flight must not change
by a single bit. ``extended``, which does use them, must change it (so the leak reached the
estimators and the check can fail).
"""

import os

import numpy as np

from quad_estimator.params import GAIN_NAMES
from quad_offline import lockstep
from quad_topology.formation_config import load_formation

CONFIG = os.path.join(os.path.dirname(__file__), '..', '..', 'quad_topology', 'config',
                      'formation.yaml')
KEYS = ('p', 'psi', 'thrust', 'est_p', 'est_psi', 'att_err')


def test_thesis_followers_ignore_what_the_leader_offers_beyond_the_thesis(monkeypatch):
    cfg = load_formation(CONFIG, gain_names=GAIN_NAMES)
    assert cfg.information == 'thesis'
    honest = lockstep.run_formation(cfg, 2.0)
    offered = []

    def leak(ref, information):
        offered.append(float(np.abs(ref.a).max()))
        return ref                                  # acceleration, jerk, snap and all
    monkeypatch.setattr(lockstep, 'leader_information', leak)
    leaky = lockstep.run_formation(cfg, 2.0)
    assert max(offered) > 1.0                       # the leader did offer more
    for k in KEYS:
        assert np.array_equal(honest[k], leaky[k]), k
    used = lockstep.run_formation(cfg.replace(information='extended'), 2.0)
    assert not np.array_equal(honest['est_p'], used['est_p'])


def test_a_formation_at_another_exchange_rate_flies_with_its_feed_forward_at_that_rate():
    """
    At ``estimator.rate_hz: 200`` the twin's controllers and their filters run at 200 Hz.

    As the graph starts them (``control_rate_hz`` = the exchange rate). Before, the twin built
    each follower's feed-forward filter for the controller's default 100 Hz, restarted it at
    every 5 ms sample, and the thesis-information formation diverged (2.6 m RMS over
    [10, 20] s, seen; at 100 Hz 1.1-1.3 cm).

    Slow: an 11 s flight of the default formation at 200 Hz.
    """
    cfg = load_formation(CONFIG, gain_names=GAIN_NAMES).replace(estimator_rate_hz=200.0)
    log = lockstep.run_formation(cfg, 11.0)
    assert np.allclose(np.diff(log['t']), 0.005)
    late = log['t'] >= 10.0
    offsets = np.asarray(cfg.offsets)
    err = np.linalg.norm(log['p'][late] - log['p0'][late][:, None, :] - offsets, axis=2)
    assert err.max() < 0.05, err.max(axis=0)

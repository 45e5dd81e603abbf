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
    assert cfg['information'] == 'thesis'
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
    used = lockstep.run_formation(dict(cfg, information='extended'), 2.0)
    assert not np.array_equal(honest['est_p'], used['est_p'])

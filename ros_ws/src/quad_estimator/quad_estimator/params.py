"""
Parameter table of the estimator node and the gains of a formation file (no ROS).

The node declares :data:`ESTIMATOR_PARAMS` (descriptors, ranges); the formation flight passes
the formation file's values under these names; the offline runner builds the same core with
:func:`gains_from_config`. The gains' defaults are those of
:class:`quad_estimator.smc.EstimatorGains`.
"""

from dataclasses import fields

from quad_core.config import ConfigError, Param
from quad_core.receivers import RECEIVER_PARAMS, START_PARAMS
from quad_core.names import WORLD_FRAME
from quad_core.ticks import LOCKSTEP_WAIT_S, MAX_TICK_JUMP_PARAM, START_WAIT_S

from .smc import EstimatorGains

GAIN_NAMES = tuple(f.name for f in fields(EstimatorGains))

_G = EstimatorGains()

#: a neighbour's newest sample is taken up to this old (sim s), then it is left out; the
#: offline twin's link model (:mod:`quad_topology.links`) takes samples up to this old too
NEIGHBOUR_TIMEOUT_S = 0.5

ESTIMATOR_PARAMS = (
    Param('agent_id', 1, 'this agent (1..n)', lo=1),
    Param('initial_position_m', [0.0, 0.0, 0.0], 'initial estimate of the leader position (m)',
          length=3),
    Param('initial_yaw_rad', 0.0, 'initial estimate of the leader yaw (rad)'),
    Param('rate_hz', 100.0, 'exchange rate in sim time (Hz)', lo=0.1, hi=1e4),
    Param('substeps_n', 10, 'Euler steps per period', lo=1, hi=10000),
) + tuple(Param(k, getattr(_G, k), 'estimator gain %s (see docs/theory.md, Chapter 4)' % k,
                lo=1e-12) for k in GAIN_NAMES) + (
    Param('lockstep', True, "wait for every in-neighbour's sample of each period"),
    Param('lockstep_wait_s', LOCKSTEP_WAIT_S, 'longest wall wait for a neighbour sample (s)',
          lo=0.0),
    MAX_TICK_JUMP_PARAM,
    Param('start_wait_s', START_WAIT_S, 'longest wall wait for the first period (s): start-up '
          'discovery of a large graph can take seconds', lo=0.0),
    Param('neighbour_timeout_s', NEIGHBOUR_TIMEOUT_S,
          'sample age (sim s) after which a neighbour counts as silent', lo=0.0),
    Param('link_seed', 0, 'seed of the link model\'s losses (quad_topology.links)'),
    Param('link_delay_periods', [0], 'link model: delay of each incoming edge from j = 0 (the '
          'leader) .. n, in exchange periods ([0]: none)'),
    Param('link_dropout', [0.0], 'link model: loss probability of each incoming edge from '
          'j = 0 .. n ([0.0]: none)'),
    Param('subscribe_ahead_s', 0.0,
          'sim time before a graph switch at which the next in-neighbours are subscribed, so '
          'their samples are there at the switch (s; 0: at the switch; free-running needs it)',
          lo=0.0),
    Param('estimate_topic_format', '/quad{}/estimate',
          'topic of agent j estimate, {} replaced by j'),
    Param('world_frame_id', WORLD_FRAME, 'world frame (ENU)'),
    Param('information', 'thesis', 'what is exchanged: thesis (position, velocity, yaw, yaw '
          'rate) or extended (also the feed-forward channels)'),
    Param('neighbour_rate_tau_s', -1.0, 'thesis: low-pass time constant of each neighbour\'s '
          'estimated rates, used to extrapolate it within a period (s; < 0: held linear)'),
) + RECEIVER_PARAMS + START_PARAMS


def gains_from_config(cfg):
    """
    Return the estimator gains of a loaded formation file.

    :param cfg: a :class:`quad_topology.formation_config.Formation`.
    :returns: :class:`~quad_estimator.smc.EstimatorGains`.
    :raises ConfigError: naming a missing gain.
    """
    missing = [k for k in GAIN_NAMES if k not in cfg.gains]
    if missing:
        raise ConfigError('%s: missing key %r' % (cfg.path,
                                                  'estimator.' + missing[0]))
    return EstimatorGains(**{k: cfg.gains[k] for k in GAIN_NAMES})

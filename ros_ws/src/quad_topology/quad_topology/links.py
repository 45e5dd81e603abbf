"""
A seeded model of the formation's links: per directed edge a delay and a dropout (no ROS).

Agent i's estimator takes, at the exchange period k, the sample of its in-neighbour j (0 the
leader) that was sent ``delay`` periods before, k - d; each sample on the edge j -> i is lost
with probability ``dropout``. When it is lost the receiver takes the newest one of that edge
that did arrive (sent before k - d; the estimator core extrapolates it from its own time), and
when none arrived within the neighbour timeout, j is left out of the period's update.

Whether the sample sent at period m on the edge j -> i is lost is a pure function of the seed,
j, i and m (a counter-based hash, splitmix64), not a stream that is consumed: the offline twin
and every estimator node of the graph, each in its own process, draw the same losses, so a
lock-step graph with impairments still equals the offline run on every sample.

The formation file's optional ``links`` section::

    links:
      seed: 0              # the losses' seed
      delay_periods: 0     # every edge's delay (exchange periods)
      dropout: 0.0         # every edge's loss probability, in [0, 1)
      edges:               # optional, per edge: from (0: the leader), to, and either value
        - {from: 0, to: 1, delay_periods: 2, dropout: 0.1}
"""

import math

import numpy as np

_M64 = (1 << 64) - 1


def _mix(x):
    """Return splitmix64's output for state ``x`` (a 64-bit integer)."""
    x = (x + 0x9E3779B97F4A7C15) & _M64
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _M64
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & _M64
    return x ^ (x >> 31)


def uniform(seed, j, i, m):
    """
    Return a number in [0, 1) that depends only on the seed, the edge j -> i and period m.

    :param seed: integer seed.
    :param j: sender (0: the leader).
    :param i: receiver (1-based).
    :param m: period index (may be negative).
    :returns: float.
    """
    h = _mix(seed & _M64)
    for v in (j, i, m):
        h = _mix(h ^ (v & _M64))
    return (h >> 11) * (1.0 / (1 << 53))


class LinkModel:
    """
    Delays and losses of the directed edges of a formation of ``n`` agents.

    :param n: agents.
    :param seed: integer seed of the losses.
    :param delay: (n, n + 1) integer array, row i - 1, column j: the delay of the edge j -> i
        (periods), or a number for every edge.
    :param dropout: (n, n + 1) array of loss probabilities in [0, 1), or a number.
    """

    def __init__(self, n, seed=0, delay=0, dropout=0.0):
        self.n, self.seed = int(n), int(seed)
        self.delay = np.broadcast_to(np.asarray(delay, dtype=int), (n, n + 1)).copy()
        self.dropout = np.broadcast_to(np.asarray(dropout, dtype=float), (n, n + 1)).copy()
        if np.any(self.delay < 0):
            raise ValueError('delays must be >= 0 periods')
        if np.any(~np.isfinite(self.dropout)) or np.any(self.dropout < 0) or \
                np.any(self.dropout >= 1):
            raise ValueError('dropout probabilities must be in [0, 1)')

    @property
    def active(self):
        """Return whether any edge is delayed or lossy."""
        return bool(self.delay.any() or self.dropout.any())

    def lost(self, j, i, m):
        """Return whether the sample sent at period ``m`` on the edge j -> i is lost."""
        p = self.dropout[i - 1, j]
        return p > 0.0 and uniform(self.seed, j, i, m) < p

    def taken(self, j, i, k, max_age):
        """
        Return the period whose sample of j agent i takes at period ``k``, or None.

        :param j: sender (0: the leader).
        :param i: receiver (1-based).
        :param k: the receiver's period.
        :param max_age: the oldest sample taken is this many periods before ``k`` (the
            neighbour timeout); none before period 0.
        :returns: int period, or None (j is left out).
        """
        m = k - int(self.delay[i - 1, j])
        while m >= max(0, k - max_age):
            if not self.lost(j, i, m):
                return m
            m -= 1
        return None

    def row(self, i):
        """Return agent i's incoming edges as node parameters (delays, dropouts: n + 1 each)."""
        return ([int(d) for d in self.delay[i - 1]], [float(p) for p in self.dropout[i - 1]])

    @classmethod
    def for_receiver(cls, n, i, seed, delays, dropouts):
        """
        Return the model of agent i's incoming edges (the others unimpaired).

        :param n: agents.
        :param i: the receiver (1-based).
        :param seed: the losses' seed.
        :param delays: its n + 1 incoming delays (periods), from j = 0 (the leader).
        :param dropouts: its n + 1 incoming loss probabilities.
        :returns: LinkModel.
        """
        delay, dropout = np.zeros((n, n + 1), dtype=int), np.zeros((n, n + 1))
        delay[i - 1], dropout[i - 1] = delays, dropouts
        return cls(n, seed, delay, dropout)


def max_age_periods(timeout_s, period_s):
    """Return the oldest sample a receiver takes, in periods, for a neighbour timeout."""
    return int(math.floor(timeout_s / period_s + 1e-9))


def links_from_doc(section, n, error):
    """
    Return the :class:`LinkModel` of a formation file's ``links`` section.

    :param section: the section (dict), or None (no impairment).
    :param n: agents.
    :param error: function text -> exception naming the file.
    :returns: LinkModel.
    :raises Exception: ``error(...)`` naming the key.
    """
    if section is None:
        return LinkModel(n)
    if not isinstance(section, dict):
        raise error("'links' must be a mapping")
    unknown = [k for k in section if k not in ('seed', 'delay_periods', 'dropout', 'edges')]
    if unknown:
        raise error('unknown key %r' % ('links.' + unknown[0]))

    def value(where, key, v):
        if key == 'delay_periods':
            if not isinstance(v, int) or isinstance(v, bool) or v < 0:
                raise error('%r must be an integer >= 0 (got %r)' % (where, v))
            return v
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not 0 <= v < 1:
            raise error('%r must be a number in [0, 1) (got %r)' % (where, v))
        return float(v)
    seed = section.get('seed', 0)
    if not isinstance(seed, int) or isinstance(seed, bool):
        raise error("'links.seed' must be an integer (got %r)" % (seed,))
    delay = np.full((n, n + 1), value('links.delay_periods', 'delay_periods',
                                      section.get('delay_periods', 0)), dtype=int)
    dropout = np.full((n, n + 1), value('links.dropout', 'dropout',
                                        section.get('dropout', 0.0)))
    for e, edge in enumerate(section.get('edges') or []):
        where = 'links.edges[%d]' % e
        if not isinstance(edge, dict) or 'from' not in edge or 'to' not in edge:
            raise error('%r must be a mapping with from and to' % where)
        j, i = edge['from'], edge['to']
        if not isinstance(j, int) or not isinstance(i, int) or not 0 <= j <= n \
                or not 1 <= i <= n or i == j:
            raise error('%r: from must be 0..%d and to 1..%d, different (got %r -> %r)'
                        % (where, n, n, j, i))
        for key in edge:
            if key not in ('from', 'to', 'delay_periods', 'dropout'):
                raise error('unknown key %r' % ('%s.%s' % (where, key)))
        if 'delay_periods' in edge:
            delay[i - 1, j] = value(where + '.delay_periods', 'delay_periods',
                                    edge['delay_periods'])
        if 'dropout' in edge:
            dropout[i - 1, j] = value(where + '.dropout', 'dropout', edge['dropout'])
    return LinkModel(n, seed, delay, dropout)

"""The seeded link model: delays, losses, the file's links section (no ROS)."""

import numpy as np
import pytest

from quad_core.config import ConfigError
from quad_topology.links import LinkModel, links_from_doc, max_age_periods, uniform

pytestmark = pytest.mark.unit


def _error(text):
    return ConfigError('f.yaml: %s' % text)


def test_losses_are_a_pure_function_of_seed_edge_and_period():
    a = [uniform(7, j, i, m) for j in range(3) for i in range(1, 4) for m in range(-5, 200)]
    b = [uniform(7, j, i, m) for j in range(3) for i in range(1, 4) for m in range(-5, 200)]
    assert a == b and all(0.0 <= u < 1.0 for u in a)
    assert a != [uniform(8, j, i, m) for j in range(3) for i in range(1, 4)
                 for m in range(-5, 200)]
    # uniform enough: the loss rate of a 30 % edge over 20 000 periods, and no correlation
    # between neighbouring periods or between the two directions of an edge
    u = np.array([uniform(1, 2, 3, m) for m in range(20000)])
    assert abs((u < 0.3).mean() - 0.3) < 0.015
    assert abs(np.corrcoef(u[:-1], u[1:])[0, 1]) < 0.03
    v = np.array([uniform(1, 3, 2, m) for m in range(20000)])
    assert abs(np.corrcoef(u, v)[0, 1]) < 0.03


def test_a_receiver_takes_the_delayed_sample_or_the_newest_that_arrived():
    links = LinkModel(3, seed=5, delay=2, dropout=0.4)
    for k in range(300):
        for j, i in ((0, 1), (1, 2), (3, 2)):
            m = links.taken(j, i, k, max_age=50)
            want = k - 2
            while want >= max(0, k - 50) and links.lost(j, i, want):
                want -= 1
            assert m == (want if want >= max(0, k - 50) else None), (j, i, k)
    # none before the first period; nothing older than the timeout
    assert LinkModel(1, delay=3).taken(0, 1, 2, 50) is None
    assert LinkModel(1, delay=3).taken(0, 1, 3, 50) == 0
    assert LinkModel(1, delay=3).taken(0, 1, 10, 2) is None
    # no impairment: the period's own sample, never lost
    plain = LinkModel(2)
    assert not plain.active and all(plain.taken(1, 2, k, 50) == k for k in range(100))


def test_the_links_section_is_read_with_errors_naming_the_key():
    links = links_from_doc({'seed': 3, 'delay_periods': 1, 'dropout': 0.1,
                            'edges': [{'from': 0, 'to': 2, 'delay_periods': 4},
                                      {'from': 1, 'to': 2, 'dropout': 0.5}]}, 2, _error)
    assert links.active and links.seed == 3
    assert links.delay.tolist() == [[1, 1, 1], [4, 1, 1]]
    assert links.dropout.tolist() == [[0.1, 0.1, 0.1], [0.1, 0.5, 0.1]]
    assert links.row(2) == ([4, 1, 1], [0.1, 0.5, 0.1])
    same = LinkModel.for_receiver(2, 2, 3, *links.row(2))
    assert all(same.taken(j, 2, k, 50) == links.taken(j, 2, k, 50)
               for j in range(3) for k in range(200))
    assert not links_from_doc(None, 2, _error).active
    for section, key in (({'dropout': 1.0}, 'links.dropout'),
                         ({'delay_periods': -1}, 'links.delay_periods'),
                         ({'delay_periods': 1.5}, 'links.delay_periods'),
                         ({'seed': 'x'}, 'links.seed'),
                         ({'jitter': 1}, 'links.jitter'),
                         ({'edges': [{'from': 0, 'to': 3}]}, 'links.edges[0]'),
                         ({'edges': [{'from': 1, 'to': 1}]}, 'links.edges[0]'),
                         ({'edges': [{'from': 0, 'to': 1, 'dropout': -0.1}]},
                          'links.edges[0].dropout'),
                         ({'edges': [{'from': 0, 'to': 1, 'lag': 1}]}, 'links.edges[0].lag')):
        with pytest.raises(ConfigError, match=r'f\.yaml: .*%s' % key.replace('[', r'\[')
                           .replace(']', r'\]')):
            links_from_doc(section, 2, _error)


def test_max_age_in_periods():
    assert max_age_periods(0.5, 0.01) == 50
    assert max_age_periods(0.5, 0.02) == 25
    assert max_age_periods(0.0, 0.01) == 0

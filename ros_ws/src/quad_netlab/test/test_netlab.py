"""Unit tests of the network lab: tc netem text, the userspace link (quad_netlab.linkem)."""

import pytest

from quad_netlab.linkem import Link
from quad_netlab.multihost import parse_netem


def test_netem_text_is_parsed_as_tc_writes_it():
    assert parse_netem('delay 5ms loss 1%') == (pytest.approx(0.005), pytest.approx(0.01))
    assert parse_netem('delay 50ms') == (pytest.approx(0.05), 0.0)
    with pytest.raises(ValueError, match='only delay and loss'):
        parse_netem('rate 1mbit')


def test_the_link_delays_every_frame_and_drops_the_given_share():
    link = Link(delay_s=0.005, loss=0.0)
    link.push(b'a', 1.0)
    link.push(b'b', 1.001)
    assert link.due(1.0049) == [] and link.next_due() == pytest.approx(1.005)
    assert link.due(1.0051) == [b'a'] and link.due(2.0) == [b'b']
    lossy = Link(delay_s=0.0, loss=0.01, seed=3)
    for k in range(20000):
        lossy.push(b'x', 0.0)
    assert 150 < lossy.dropped < 250 and len(lossy.due(0.0)) == 20000 - lossy.dropped

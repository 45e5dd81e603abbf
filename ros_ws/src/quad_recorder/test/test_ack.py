"""The recorder's acknowledgement rule (:mod:`quad_recorder.ack`)."""

from quad_recorder.ack import acknowledged

MS = 1_000_000


def test_the_oldest_newest_stamp_is_acknowledged_while_every_topic_keeps_up():
    """Every topic within the lag: the oldest of the newest stamps, as before the rule."""
    latest = {'/quad1/odom': 120 * MS, '/quad1/estimate': 110 * MS, '/quad2/odom': 130 * MS}
    assert acknowledged(latest, 300 * MS) == (110 * MS, [])
    assert acknowledged(latest, 0) == (110 * MS, [])


def test_a_topic_that_stopped_is_left_out_until_it_catches_up():
    """A hung node's topic past the lag is left out; back within it, it counts again."""
    latest = {'/quad1/odom': 900 * MS, '/quad4/estimate': 500 * MS, '/quad2/odom': 880 * MS}
    assert acknowledged(latest, 300 * MS) == (880 * MS, ['/quad4/estimate'])
    assert acknowledged(latest, 0) == (500 * MS, [])         # 0: never left out
    latest['/quad4/estimate'] = 600 * MS                        # exactly at the lag: kept
    assert acknowledged(latest, 300 * MS) == (600 * MS, [])


def test_a_topic_that_never_delivered_is_left_out_once_the_others_are_past_the_lag():
    """A topic with no sample yet holds the start, until the others are past the lag."""
    latest = {'/a': -1, '/b': 100 * MS}
    assert acknowledged(latest, 300 * MS) == (-1, [])
    latest['/b'] = 400 * MS
    assert acknowledged(latest, 300 * MS) == (400 * MS, ['/a'])
    assert acknowledged({}, 300 * MS) == (-1, [])

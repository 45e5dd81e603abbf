"""The lock-step estimator's wait for its in-neighbours' samples (:mod:`quad_estimator.waits`)."""

from quad_estimator.waits import NeighbourWaits

S = 1_000_000_000


def _waits():
    return NeighbourWaits(wait_s=2.0, start_wait_s=10.0, receiver_wait_s=3.0)   # (3 hosts)


def test_a_new_subscription_waits_for_the_senders_hold_too():
    w = _waits()
    assert w.limit_s([2], first=False) == 2.0
    w.subscribed(2, 9 * S)
    assert w.is_new(2)
    assert w.limit_s([2], first=False) == 3.0
    assert w.limit_s([3], first=False) == 2.0       # (another neighbour: not new)
    assert w.limit_s([2], first=True) == 10.0       # (the start wait is longer still)


def test_a_sample_from_before_the_subscription_does_not_end_its_longer_wait():
    # (a reliable writer handed the newly paired reader samples of its history at pairing,
    # just before the one of the switching instant; they cut the wait to 2 s)
    w = _waits()
    w.subscribed(2, 9 * S)
    w.sample(2, 8 * S + 120_000_000)
    w.sample(2, 9 * S - 10_000_000)
    assert w.is_new(2) and w.limit_s([2], first=False) == 3.0
    w.sample(2, 9 * S)
    assert not w.is_new(2) and w.limit_s([2], first=False) == 2.0


def test_a_dropped_then_renewed_subscription_is_new_again():
    w = _waits()
    w.subscribed(2, 7 * S)
    w.sample(2, 7 * S)
    w.dropped(2)
    w.sample(2, 9 * S)                              # (a late one of the old subscription)
    assert not w.is_new(2)
    w.subscribed(2, 9 * S)
    assert w.is_new(2)


def test_a_shorter_hold_than_the_wait_adds_nothing():
    # (one host: receiver_wait_s 1 s; a hung new neighbour is reported silent after 2 s)
    w = NeighbourWaits(wait_s=2.0, start_wait_s=10.0, receiver_wait_s=1.0)
    w.subscribed(2, 9 * S)
    assert w.limit_s([2], first=False) == 2.0

"""
What ``/recorder/ack`` acknowledges: the pure rule, no ROS.

The recorder acknowledges the oldest of the newest stamps of its ``ack_topics``, so a clock
that waits for it cannot run ahead of the recorder and the bag is complete. A topic that has
stopped (a hung or dead node's) would hold that acknowledgement forever: the clock then gives
up waiting for the recorder (one late tick), and from then on nothing keeps the graph from
outrunning the recorder, whose backlog can then overflow the writers' history (keep last
100: one second at 100 Hz) and lose samples from the bag without a word (DDS does not report
them as lost). So a topic whose newest stamp lags the newest of all by more than ``lag_ns`` is
left out until it catches up, and the acknowledgement goes on with the topics that keep up
(the clock waits for it again once it moves: :mod:`quad_sim.clock_node`).
"""


def acknowledged(latest, lag_ns):
    """
    Return the stamp to acknowledge and the topics left out of it.

    :param latest: dict topic -> its newest stamp (ns; -1: none yet).
    :param lag_ns: how far (ns of sim time) a topic may lag the newest before it is left out
        (0: never left out).
    :returns: (stamp, sorted list of the topics left out); stamp -1 without topics.
    """
    if not latest:
        return -1, []
    stamps = latest.values()
    oldest = min(stamps)
    floor = max(stamps) - lag_ns
    if lag_ns <= 0 or oldest >= floor:
        return oldest, []           # (every topic keeps up: the common case, in one pass)
    out = sorted(t for t, v in latest.items() if v < floor)
    return min(v for v in stamps if v >= floor), out

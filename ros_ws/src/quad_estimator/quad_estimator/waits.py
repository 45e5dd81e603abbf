"""
How long a lock-step estimator waits for an in-neighbour's sample (pure, no rclpy).

A neighbour the estimator has just subscribed to (at a graph switch) is waited for up to
``receiver_wait_s`` if that is longer than ``lockstep_wait_s``: its sender holds the sample of
the switching instant until the writer has paired with the new subscription
(:class:`quad_core.receivers.ReceiverGate`, up to ``receiver_wait_s`` from when the sender,
in lock-step with this estimator, reached the instant), which through a discovery server on a
loaded machine took 2.02 s (three hosts: ``receiver_wait_s`` 3 s). (Not the sum of the two:
the other nodes of the graph wait ``lockstep_wait_s`` for this one, and a longer wait put it
a second behind the clock instead of reporting a hung neighbour silent.) The subscription stays new
until a sample stamped at or after the instant it was made for arrives. An older sample
does not end it: a reliable writer may hand a newly paired reader samples from its history
that were written before the subscription (seen with Fast DDS), and those arrive at the
moment of pairing, just before the awaited one. (Taking them as the neighbour's delivery cut
the wait to ``lockstep_wait_s`` when it had already run that long: the estimator stepped
without a sample that came 15 ms later, and the graph no longer equalled the offline run.)
"""


class NeighbourWaits:
    """
    The wall-time limit of a lock-step estimator's wait for its in-neighbours' samples.

    :param wait_s: wait for a neighbour that has delivered since its subscription (s).
    :param start_wait_s: wait at the first period (s).
    :param receiver_wait_s: the senders' longest hold for a new subscription (s; 0: samples
        are not held).
    """

    def __init__(self, wait_s, start_wait_s, receiver_wait_s):
        self.wait_s = wait_s
        self.start_wait_s = start_wait_s
        self.receiver_wait_s = receiver_wait_s
        self.new = {}           # neighbour -> first period (ns) its new subscription is for

    def subscribed(self, j, t_ns):
        """
        Note a new subscription to neighbour ``j``, made for the period of ``t_ns``.

        :param j: neighbour id (0: the leader).
        :param t_ns: the period (sim ns) the subscription is made for.
        """
        self.new[j] = t_ns

    def dropped(self, j):
        """
        Forget neighbour ``j`` (its subscription was destroyed).

        :param j: neighbour id.
        """
        self.new.pop(j, None)

    def sample(self, j, stamp_ns):
        """
        Note a sample of ``j``; one of the subscription's own periods ends its newness.

        :param j: neighbour id.
        :param stamp_ns: the sample's stamp (sim ns).
        """
        if j in self.new and stamp_ns >= self.new[j]:
            del self.new[j]

    def is_new(self, j):
        """
        Return whether ``j``'s subscription has not delivered one of its own periods yet.

        :param j: neighbour id.
        :returns: bool.
        """
        return j in self.new

    def limit_s(self, missing, first):
        """
        Return the longest wall wait (s) for the samples of ``missing``.

        :param missing: ids of the neighbours whose sample of the period has not come.
        :param first: whether the period is the estimator's first.
        :returns: float.
        """
        limit = self.start_wait_s if first else self.wait_s
        if any(j in self.new for j in missing):
            limit = max(limit, self.receiver_wait_s)
        return limit

"""
The ticks of one clock (pure: no ROS).

A node stepped by ``/clock`` takes each tick through :class:`TickFilter`: the ticks of the
graph's clock follow each other by one period (a reader that fell behind by up to its QoS
depth sees larger steps), while a second ``/clock`` publisher (another run in the domain, a
replayed bag, a user's test) sends stamps that go back or leap ahead. Those are rejected and
counted instead of moving the node's time. A node's own clock can leap too, for a node that
was stopped (SIGSTOP) while the others went on: its reader then gets the newest ticks only. A
leap is taken when the next tick continues from it (two ticks in a row beyond the range);
another clock's ticks come interleaved with this clock's, which stay in range and clear it.
A step within the range that skips ticks (more than 1.5 of the clock's periods, the smallest
step seen) is a gap: reliable ticks are lost only when a reader was cut off or stopped for
longer than the clock's QoS history holds, so the ticks in between never arrive
(:attr:`TickFilter.gaps`; a simulator pauses over a gap as over a leap).
(Jazzy's rclpy tells a callback no publisher id, and its events executor takes no message
info at all, so the ticks' own order is what tells the clocks apart.)
"""

from .config import Param

#: the lock-step waits every node of a lock-step graph shares (wall s), one default each: the
#: longest wait for what a period needs (a command, a neighbour's sample, the
#: acknowledgements), and for the first period (start-up discovery of a large graph)
LOCKSTEP_WAIT_S = 2.0
START_WAIT_S = 30.0

#: the parameter of every node stepped by /clock
MAX_TICK_JUMP_PARAM = Param('max_tick_jump_s', 1.0,
                            'a /clock tick more than this far ahead of the newest (sim s), or '
                            'older than it, comes from another clock: rejected and counted',
                            lo=0.001)


class TickFilter:
    """
    Accept the ticks of the clock a node started with; count the others.

    :param max_jump_ns: largest accepted step from the newest tick (ns).
    """

    def __init__(self, max_jump_ns):
        self.max_jump_ns = int(max_jump_ns)
        self.last_ns = None
        self.rejected = 0
        #: whether the last tick refused was rejected (True) or only a repeat (False)
        self.was_rejected = False
        self.leap_ns = None         # a rejected tick beyond the range: a leap if continued
        #: leaps of this clock taken (a node that fell behind)
        self.leaps = 0
        #: the clock's period as seen (the smallest step between two ticks taken), or None
        self.period_ns = None
        #: steps within the range that skipped ticks (more than 1.5 periods): ticks that never
        #: arrived (a host cut off, or a reader stopped longer than the QoS history holds)
        self.gaps = 0

    def take(self, t_ns):
        """
        Return whether tick ``t_ns`` belongs to this clock and is new.

        The first tick is taken as is; a repeat of the newest is ignored (not counted); an
        older one or one more than ``max_jump_ns`` ahead is rejected and counted, unless it
        continues (within ``max_jump_ns``) from such a tick just rejected: then this clock
        leapt, and it is taken (counted in :attr:`leaps`).

        :param t_ns: the tick's stamp (ns).
        :returns: bool.
        """
        self.was_rejected = False
        if self.last_ns is not None:
            if t_ns == self.last_ns:
                return False
            ok = self.last_ns < t_ns <= self.last_ns + self.max_jump_ns
            if not ok and self.leap_ns is not None and \
                    self.leap_ns < t_ns <= self.leap_ns + self.max_jump_ns:
                ok = True
                self.leaps += 1
            if not ok:
                self.rejected += 1
                self.was_rejected = True
                self.leap_ns = t_ns if t_ns > self.last_ns else None
                return False
        self.leap_ns = None
        if self.last_ns is not None and t_ns > self.last_ns:
            step = t_ns - self.last_ns
            if self.period_ns is None or step < self.period_ns:
                self.period_ns = step
            elif 2 * step > 3 * self.period_ns:
                self.gaps += 1
        self.last_ns = t_ns
        return True

    def follow(self, t_ns):
        """
        Move the newest tick up to ``t_ns``, a time of this clock read elsewhere; count nothing.

        For a node that reads its ROS time rarely (only once its messages stop,
        :class:`quad_core.node_utils.QuietTimer`): the stamps of its own graph's messages keep
        the filter at this clock's time, so the first reading after a long flight is not a
        leap. An older ``t_ns`` changes nothing.

        :param t_ns: a stamp (ns) of a message of the same run.
        """
        if self.last_ns is None or t_ns > self.last_ns:
            self.last_ns = t_ns
            self.leap_ns = None

    def far_ahead(self, t_ns):
        """
        Return whether a stamp is more than ``max_jump_ns`` ahead of this clock.

        This clock's time is its newest tick, or a leap not taken yet (a node that was
        stopped may see its neighbours' newer samples before its own clock's ticks).

        :param t_ns: a stamp (ns) of a message of the same run.
        :returns: bool (False before the first tick).
        """
        known = [v for v in (self.last_ns, self.leap_ns) if v is not None]
        return bool(known) and t_ns - max(known) > self.max_jump_ns

    def behind(self, t_ns):
        """
        Return whether ``t_ns`` is more than ``max_jump_ns`` behind this clock's newest tick.

        A node that stepped to such a time was stopped while the others went on: the data it
        would wait for there are gone.

        :param t_ns: the node's own time (ns).
        :returns: bool.
        """
        return self.last_ns is not None and self.last_ns - t_ns > self.max_jump_ns

    def warning(self, t_ns):
        """
        Return the warning for a rejected tick, or None after a repeat.

        :param t_ns: the refused tick (ns).
        :returns: str or None.
        """
        if not self.was_rejected:
            return None
        return ('rejected a /clock tick of t=%.3f s from another clock (newest t=%.3f s; %d '
                'so far)' % (t_ns * 1e-9, self.last_ns * 1e-9, self.rejected))

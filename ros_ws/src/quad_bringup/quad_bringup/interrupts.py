"""Ctrl-C and SIGTERM while a graph runs: noted, then raised where the harness can act."""

import signal
import threading
import time


class StopSignals:
    """
    SIGINT (Ctrl-C) and SIGTERM (``timeout``, ``kill``) as a KeyboardInterrupt at a safe point.

    The handler only notes the signal and :meth:`raise_pending` raises it (the harness calls
    it after each spin): raised inside a callback that rclpy's C++ executor runs it would
    come out as a RuntimeError. Installed only in the main thread (Python's rule); elsewhere
    the signals keep their handlers.
    """

    def __init__(self):
        self.pending = None
        #: monotonic time of the first SIGINT or SIGTERM (None before one came; the harness
        #: sets it at a failed start too)
        self.first_at = None
        self._old = None

    def install(self):
        """Note SIGINT and SIGTERM from now on."""
        if threading.current_thread() is threading.main_thread():
            self._old = (signal.signal(signal.SIGTERM, self._note),
                         signal.signal(signal.SIGINT, self._note))

    def _note(self, signum, _frame):
        self.pending = signum
        if self.first_at is None:
            self.first_at = time.monotonic()

    def note_failure(self):
        """
        Count a failed start as a signal (the deadline of :meth:`left` runs from now).

        :returns: True.
        """
        self.first_at = self.first_at or time.monotonic()
        return True

    def left(self, budget_s):
        """
        Return what is left of ``budget_s`` since the first signal (all of it before one).

        :param budget_s: seconds.
        :returns: float, at least 0.
        """
        if self.first_at is None:
            return budget_s
        return max(0.0, budget_s - (time.monotonic() - self.first_at))

    def raise_pending(self):
        """
        Raise the noted signal, once.

        :raises KeyboardInterrupt: when SIGINT or SIGTERM came since the last call.
        """
        if self.pending is not None:
            signum, self.pending = self.pending, None
            raise KeyboardInterrupt('signal %d' % signum)

    def closing(self, kill):
        """
        While the graph stops: a further SIGTERM does not cut that short, a Ctrl-C ``kill()``s.

        :param kill: callable that kills what is left at once.
        """
        if self._old is not None:
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
            signal.signal(signal.SIGINT, lambda *_: kill())

    def restore(self):
        """Give SIGINT and SIGTERM their handlers back."""
        if self._old is not None:
            signal.signal(signal.SIGTERM, self._old[0])
            signal.signal(signal.SIGINT, self._old[1])
            self._old = None

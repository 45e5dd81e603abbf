"""
What a node reports about itself once per second of sim time (pure: no ROS).

A node hands :class:`Health` its cumulative counters (rejected inputs, late or left-out
periods, active limits, ...) and the conditions that hold now (a failsafe flying, a neighbour
silent, a reference held), each with its level. The report's level is the worst condition's,
raised to WARN when a counter named in ``warn_on`` grew since the last report; its message
says what holds and what grew. :mod:`quad_core.diagnostics` publishes it as
``diagnostic_msgs/DiagnosticArray`` on ``/diagnostics`` (the levels are those of
``diagnostic_msgs/DiagnosticStatus``), and :func:`transitions` turns a run's reports into the
moments a node's level or message changed.
"""

OK, WARN, ERROR, STALE = 0, 1, 2, 3
LEVEL_NAMES = ('OK', 'WARN', 'ERROR', 'STALE')
#: sim time between two reports (ns)
PERIOD_NS = 1_000_000_000


class Health:
    """
    One node's periodic health report.

    :param warn_on: counter names whose growth since the last report is a WARN.
    :param period_ns: sim time between reports.
    """

    def __init__(self, warn_on=(), period_ns=PERIOD_NS):
        self.warn_on = tuple(warn_on)
        self.period_ns = int(period_ns)
        self.next_ns = self.period_ns
        self.last = {}

    def due(self, t_ns):
        """
        Return whether a report is due at sim time ``t_ns`` (the first at one period).

        :param t_ns: sim time (ns).
        :returns: bool (True once per period: the next one is due a period later).
        """
        if t_ns < self.next_ns:
            return False
        self.next_ns = (t_ns // self.period_ns + 1) * self.period_ns
        return True

    def report(self, counters, conditions=()):
        """
        Return the report of now.

        :param counters: dict name -> cumulative count (or any value shown as is).
        :param conditions: iterable of (level, text) that hold now.
        :returns: (level, message, values) with values a list of (key, str).
        """
        level, parts = OK, []
        for lv, text in conditions:
            level = max(level, int(lv))
            parts.append(text)
        grew = []
        for k in self.warn_on:
            v = counters.get(k, 0)
            if v > self.last.get(k, 0):
                grew.append('%s +%d' % (k, v - self.last.get(k, 0)))
            self.last[k] = v
        if grew:
            level = max(level, WARN)
            parts.append('since the last report: ' + ', '.join(grew))
        values = [(k, str(v)) for k, v in counters.items()]
        return level, '; '.join(parts) or 'ok', values


class LateWindow:
    """
    Periods flown on a late input, counted per report (a graph that cannot keep up).

    A node stepped by the clock counts each period it flies (:meth:`count`); a period whose
    input is older than the node's bound is late. :meth:`condition` returns ERROR when more
    than ``fraction`` of the periods since the previous report were late: in a free-running
    graph the node acts on the newest input it holds, so a graph slower than its clock shows
    as late periods, not as waits.

    :param fraction: share of late periods in one report period that is an ERROR (0..1).
    """

    def __init__(self, fraction):
        self.fraction = float(fraction)
        self.late = self.periods = 0          # cumulative
        self._late0 = self._periods0 = 0      # at the previous report

    def count(self, late):
        """
        Count one period.

        :param late: whether its input was late.
        """
        self.periods += 1
        self.late += bool(late)

    def condition(self, what):
        """
        Return the conditions of the periods since the previous report, and start a new one.

        :param what: the late input and its bound, for the message (e.g. ``'a command older
            than 20 ms'``).
        :returns: list of (level, text): one ERROR, or empty. The text is the same for every
            report of an episode (the counts are the node's counters), so a run's report
            lists the episode once (:func:`transitions`).
        """
        late, periods = self.late - self._late0, self.periods - self._periods0
        self._late0, self._periods0 = self.late, self.periods
        if periods and late > self.fraction * periods:
            return [(ERROR, 'cannot keep up with the clock: over %.0f %% of the periods since '
                     'the last report flown on %s' % (100.0 * self.fraction, what))]
        return []


def transitions(reports):
    """
    Return the moments a node's report changed level or message.

    A node's first report counts when it is not OK; a WARN about grown counters that follows
    another one is the same episode.

    :param reports: iterable of (t_ns, name, level, message), in time order.
    :returns: list of dicts ``{t_s, node, level, what}`` (level as a name).
    """
    last, out = {}, []
    for t_ns, name, level, message in reports:
        prev = last.get(name)
        cur = (int(level), message)
        last[name] = cur
        if prev == cur or (prev is None and cur[0] == OK):
            continue
        if prev is not None and prev[0] == cur[0] == WARN and message.startswith(
                'since the last report') and prev[1].startswith('since the last report'):
            continue        # the same kind of warning again: one entry per episode
        out.append({'t_s': round(t_ns * 1e-9, 3), 'node': name,
                    'level': LEVEL_NAMES[min(int(level), STALE)], 'what': message})
    return out

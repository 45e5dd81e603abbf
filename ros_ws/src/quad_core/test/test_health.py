"""Unit tests of the health reports behind /diagnostics (quad_core.health)."""

import pytest

from quad_core.health import ERROR, OK, WARN, Health, transitions

pytestmark = pytest.mark.unit


def test_a_report_is_due_once_per_second_of_sim_time_from_one_second():
    h = Health()
    due = [t for t in range(0, 3_500_000_000, 10_000_000) if h.due(t)]
    assert due == [1_000_000_000, 2_000_000_000, 3_000_000_000]
    h = Health()
    assert h.due(2_500_000_000) and not h.due(2_990_000_000) and h.due(3_000_000_000)


def test_level_is_the_worst_condition_and_a_grown_counter_warns_once():
    h = Health(warn_on=('rejected',))
    assert h.report({'rejected': 0, 'mode': 'command'}) == (
        OK, 'ok', [('rejected', '0'), ('mode', 'command')])
    level, msg, _ = h.report({'rejected': 3})
    assert level == WARN and msg == 'since the last report: rejected +3'
    assert h.report({'rejected': 3})[0] == OK          # no growth since: OK again
    level, msg, _ = h.report({'rejected': 3}, [(WARN, 'holding'), (ERROR, 'motors off')])
    assert level == ERROR and msg == 'holding; motors off'


def test_transitions_keep_changes_only():
    reports = [(1_000_000_000, '/a', OK, 'ok'), (1_000_000_000, '/b', WARN, 'x'),
               (2_000_000_000, '/a', OK, 'ok'), (2_000_000_000, '/b', WARN, 'x'),
               (3_000_000_000, '/a', ERROR, 'motors off'), (3_000_000_000, '/b', OK, 'ok'),
               (4_000_000_000, '/a', WARN, 'since the last report: r +1'),
               (5_000_000_000, '/a', WARN, 'since the last report: r +2')]
    assert transitions(reports) == [
        {'t_s': 1.0, 'node': '/b', 'level': 'WARN', 'what': 'x'},
        {'t_s': 3.0, 'node': '/a', 'level': 'ERROR', 'what': 'motors off'},
        {'t_s': 3.0, 'node': '/b', 'level': 'OK', 'what': 'ok'},
        {'t_s': 4.0, 'node': '/a', 'level': 'WARN', 'what': 'since the last report: r +1'}]


def test_ticks_of_another_clock_are_rejected_and_counted():
    from quad_core.ticks import TickFilter
    f = TickFilter(max_jump_ns=1_000_000_000)
    taken = [t for t in (5_000_000, 10_000_000, 10_000_000, 20_000_000, 0, 900_000_000_000,
                         30_000_000, 1_030_000_000, 1_030_000_001 + 1_000_000_000)
             if f.take(t)]
    assert taken == [5_000_000, 10_000_000, 20_000_000, 30_000_000, 1_030_000_000]
    assert f.rejected == 3         # 0 (back), 900 s (a leap), and the last (1 s + 1 ns ahead)


def test_a_leap_of_the_own_clock_is_taken_once_the_next_tick_continues_it():
    from quad_core.ticks import TickFilter
    s = 10_000_000
    f = TickFilter(max_jump_ns=1_000_000_000)
    assert f.take(500 * s)
    # another clock, interleaved with this one at 100 s ahead: never taken
    for k in range(1, 30):
        assert not f.take(10_000 * s + k * s)
        assert f.take(500 * s + k * s)
    assert f.rejected == 29 and f.leaps == 0 and f.last_ns == 529 * s
    # this node was stopped for 3 s: the ticks it gets next all lie beyond the range
    assert not f.take(830 * s)                 # rejected at first ...
    assert f.take(831 * s) and f.take(832 * s)  # ... taken once the next one continues it
    assert f.leaps == 1 and f.last_ns == 832 * s


def test_far_ahead_and_behind_are_measured_from_the_clock_and_a_pending_leap():
    from quad_core.ticks import TickFilter
    s = 10_000_000
    f = TickFilter(max_jump_ns=1_000_000_000)
    assert not f.far_ahead(10_000 * s) and not f.behind(0)     # no tick yet: nothing known
    assert f.take(200 * s)
    assert not f.far_ahead(300 * s) and f.far_ahead(300 * s + 1)
    assert not f.behind(100 * s) and f.behind(100 * s - 1)
    # stopped 3 s: the first tick after it is a leap not taken yet; a neighbour's sample of
    # that time is not another clock's
    assert not f.take(500 * s)
    assert not f.far_ahead(550 * s) and f.far_ahead(600 * s + 1)
    assert f.take(501 * s)
    assert f.behind(201 * s) and not f.behind(401 * s)


def test_lost_ticks_within_the_range_are_a_gap():
    from quad_core.ticks import TickFilter
    s = 10_000_000
    f = TickFilter(max_jump_ns=1_000_000_000)
    for k in range(100, 110):
        assert f.take(k * s)
    assert f.period_ns == s and f.gaps == 0
    assert f.take(160 * s)                     # 0.5 s of ticks never arrived (within range)
    assert f.gaps == 1 and f.leaps == 0
    assert f.take(161 * s) and f.take(163 * s)     # one lost tick is a gap too
    assert f.gaps == 2 and f.period_ns == s


def test_late_periods_over_the_fraction_since_the_last_report_are_an_error():
    from quad_core.health import LateWindow
    w = LateWindow(0.1)
    assert w.condition('x') == []                  # nothing flown: nothing to say
    for k in range(100):
        w.count(k < 10)                            # 10 %: not over it
    assert w.condition('x') == []
    for k in range(100):
        w.count(k < 11)
    (level, text), = w.condition('a command older than 20 ms')
    assert level == ERROR and text == ('cannot keep up with the clock: over 10 % of the periods '
                                       'since the last report flown on a command older than '
                                       '20 ms')
    for k in range(50):
        w.count(False)                             # a new report period, all on time
    assert w.condition('x') == [] and (w.late, w.periods) == (21, 250)

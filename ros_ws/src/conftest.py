"""
pytest markers of the whole workspace, registered in one place.

* ``integration``: starts real node processes (each test in its own ROS domain);
* ``slow``: a test that takes more than a few seconds: long offline flights, and every test
  whose docstring has a paragraph that opens with "Slow" (it says why; given automatically),
  so ``scripts/test.sh -m "not slow"`` is the edit loop;
* ``unit``: everything else, given automatically: ``scripts/test.sh -m unit`` runs the fast
  tests in seconds.

Under pytest-xdist (``scripts/test.sh`` runs two workers) every integration test is in one
group, :data:`GRAPH_GROUP`, so one worker runs them one after the other (one graph of processes
on the machine at a time, as its timing assumes, and the network-namespace tests never overlap)
while the other runs the pure tests beside it. There a pure test runs at niceness
:data:`PURE_NICE` (when the session may lower it again: root), an integration test at 0: the
graph's processes, started by the worker, inherit 0 and the pure tests take the CPU the graph
leaves (the graph is the suite's critical path; at equal priority the pure tests' flights took
a quarter of its CPU share). (The pure tests assert nothing a scheduler delay can change.)
"""

import os

import pytest

MARKERS = {
    'unit': 'fast test of a pure core or helper (given to every test not marked otherwise)',
    'integration': 'starts real node processes in its own ROS domain',
    'slow': 'takes more than a few seconds (long offline flights, graphs that fly for long)',
}


def pytest_configure(config):
    """Register the markers."""
    for name, text in MARKERS.items():
        config.addinivalue_line('markers', '%s: %s' % (name, text))


#: the pytest-xdist group of every integration test (``--dist loadgroup``)
GRAPH_GROUP = 'graphs'


def pytest_collection_modifyitems(config, items):
    """Mark slow what says why it is slow, the rest unit (if not integration); group graphs."""
    for item in items:
        if _why(item) and not item.get_closest_marker('slow'):
            item.add_marker(pytest.mark.slow)
        if item.get_closest_marker('integration'):
            item.add_marker(pytest.mark.xdist_group(GRAPH_GROUP))
        elif not item.get_closest_marker('slow'):
            item.add_marker(pytest.mark.unit)


_TIMES, _WHY = {}, {}


def _why(item):
    """Return what a test says about its cost: its docstring's paragraph that opens 'Slow'."""
    doc = getattr(getattr(item, 'function', None), '__doc__', None) or ''
    for para in doc.split('\n\n'):
        text = ' '.join(para.split())
        if text.lower().startswith('slow'):
            return text
    return None


#: niceness of a pure test under pytest-xdist (an integration test runs at 0)
PURE_NICE = 10


def _priority(item):
    """Set this worker's niceness for ``item`` (pure: :data:`PURE_NICE`; graphs: 0)."""
    if not os.environ.get('PYTEST_XDIST_WORKER') or os.geteuid() != 0:
        return                  # (without root a niceness once raised cannot come down)
    want = 0 if item.get_closest_marker('integration') else PURE_NICE
    if os.getpriority(os.PRIO_PROCESS, 0) != want:
        os.setpriority(os.PRIO_PROCESS, 0, want)


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    """Carry the test's reason for its cost in its reports (also across pytest-xdist)."""
    _priority(item)
    why = _why(item)
    if why:
        item.user_properties.append(('why_slow', why))


def pytest_runtest_logreport(report):
    """Add up each test's setup, call and teardown time, and keep its reason."""
    _TIMES[report.nodeid] = _TIMES.get(report.nodeid, 0.0) + report.duration
    for key, value in getattr(report, 'user_properties', ()):
        if key == 'why_slow':
            _WHY[report.nodeid] = value


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    """After the durations, say why each of the 15 slowest tests takes that long."""
    slow = sorted(_TIMES.items(), key=lambda kv: -kv[1])[:15]
    if not slow:
        return
    terminalreporter.write_sep('=', 'why the slowest tests are slow')
    for nodeid, t in slow:
        terminalreporter.write_line('%6.1fs %s: %s' % (
            t, nodeid.split('::', 1)[-1], _WHY.get(nodeid, 'its docstring says nothing')))

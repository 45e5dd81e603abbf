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

The fixtures of the integration tests of every package are here too: each test gets its own
ROS domain kept to this machine (``domain_id``, ``module_domain_id``), and the Fast DDS shared
memory that killed node processes leave is removed before and after the session; at the end
of the run none of it may be left (:func:`pytest_sessionfinish`).
"""

import itertools
import os
import shutil
import subprocess

import pytest

from quad_bringup import shm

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


# --- the integration tests' ROS domains and shared memory (every package's tests) ---

def _worker():
    worker = os.environ.get('PYTEST_XDIST_WORKER', '')
    return int(worker[2:]) % 4 if worker.startswith('gw') and worker[2:].isdigit() else 0


# Each pytest-xdist worker (gw0, gw1, ...; without xdist: the one session) has domains of its
# own, so two tests running at once never share one: 20 for the domain_id fixture
# (1-20, 21-40, ...) and 25 that the tools' `--domain-id auto` may take (101-125, 126-150, ...;
# quad_bringup.domains.AUTO_DOMAINS_ENV).
_BLOCK = 1 + 20 * _worker()
_DOMAINS = itertools.count()
os.environ['QUAD_AUTO_DOMAINS'] = '%d-%d' % (101 + 25 * _worker(), 125 + 25 * _worker())
# and every flight tool started by a test skips the check for a graph already in its domain
# (3.5 s each): no other test uses the domain (quad_bringup.domains.DOMAIN_CHECK_ENV); the
# tests of that check, and of the README's main job, set it back
os.environ['QUAD_DOMAIN_CHECK_S'] = '0'


def _take_domain(mp):
    """Take the next domain of this worker's block into ``mp``'s environment, localhost only."""
    dom = _BLOCK + next(_DOMAINS) % 20
    mp.setenv('ROS_DOMAIN_ID', str(dom))
    mp.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    return dom


@pytest.fixture
def domain_id(monkeypatch):
    """
    Return a fresh ROS domain id, set in the environment, discovery kept to localhost.

    No other test uses it, so the tests that run a harness themselves skip its check for a
    graph already in the domain (``check_domain=False``, 3.5 s each); that check has tests of
    its own.
    """
    return _take_domain(monkeypatch)


@pytest.fixture(scope='module')
def module_domain_id():
    """Return a fresh ROS domain id like :func:`domain_id`, for a module's shared flight."""
    with pytest.MonkeyPatch.context() as mp:
        yield _take_domain(mp)


def _fastdds_shm_clean():
    """Run ``fastdds shm clean``; return its output ('' without the tool)."""
    exe = shutil.which('fastdds')
    if not exe:
        return ''
    return subprocess.run([exe, 'shm', 'clean'], capture_output=True, text=True,
                          timeout=60).stdout


@pytest.fixture(scope='session', autouse=True)
def clean_fast_dds_shared_memory():
    """Remove the shared memory that killed node processes leave, before and after the tests."""
    def clean():
        _fastdds_shm_clean()
        shm.remove_stale()
    clean()
    yield
    clean()


#: at the end of the run, files of processes dead at least this long (s) must be gone
END_MIN_AGE_S = 5.0


def pytest_sessionfinish(session, exitstatus):
    """
    At the end of the run (the controller, after every worker): no Fast DDS file of the dead.

    The suite SIGKILLs nodes; what they leave is removed with the product's own cleaner
    (:func:`quad_bringup.shm.remove_stale`, which a harness runs before every graph), then
    ``fastdds shm clean``, Fast DDS's own check by lock file, must find no zombie left: else
    the run fails, naming them.
    """
    if os.environ.get('PYTEST_XDIST_WORKER'):
        return
    shm.remove_stale(min_age_s=END_MIN_AGE_S)
    out = _fastdds_shm_clean()
    zombies = [ln for ln in out.splitlines() if 'zombie' in ln and not ln.startswith('0 ')]
    left = shm.stale(min_age_s=END_MIN_AGE_S)
    if zombies or left:
        session.config.get_terminal_writer().line(
            'Fast DDS shared memory of dead processes left after the run: %s %s'
            % (zombies, left), red=True)
        session.exitstatus = pytest.ExitCode.TESTS_FAILED

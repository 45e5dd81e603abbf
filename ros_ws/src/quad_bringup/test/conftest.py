"""Fixtures of the integration tests: each test gets its own ROS domain kept to this machine."""

import itertools
import os
import shutil
import subprocess
import time

import pytest


def _worker():
    worker = os.environ.get('PYTEST_XDIST_WORKER', '')
    return int(worker[2:]) % 4 if worker.startswith('gw') and worker[2:].isdigit() else 0


# Each pytest-xdist worker (gw0, gw1, ...; without xdist: the one session) has domains of its
# own, so two tests running at once never share one: 20 for the domain_id fixture
# (1-20, 21-40, ...) and 25 that the tools' `--domain-id auto` may take (101-125, 126-150, ...;
# quad_bringup.harness.AUTO_DOMAINS_ENV).
_BLOCK = 1 + 20 * _worker()
_DOMAINS = itertools.count()
os.environ['QUAD_AUTO_DOMAINS'] = '%d-%d' % (101 + 25 * _worker(), 125 + 25 * _worker())
# and every flight tool started by a test skips the check for a graph already in its domain
# (3.5 s each): no other test uses the domain (quad_bringup.harness.DOMAIN_CHECK_ENV); the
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


def _in_use_shm():
    """Return the /dev/shm paths some live process maps or holds open."""
    used = set()
    for pid in filter(str.isdigit, os.listdir('/proc')):
        try:
            with open('/proc/%s/maps' % pid) as f:
                used.update(ln.split(None, 5)[5].strip() for ln in f
                            if '/dev/shm/' in ln and len(ln.split(None, 5)) == 6)
            fd_dir = '/proc/%s/fd' % pid
            used.update(os.readlink(os.path.join(fd_dir, fd)) for fd in os.listdir(fd_dir))
        except OSError:
            continue
    return used


def _remove_dead_shm(min_age_s=60.0):
    """
    Remove Fast DDS shared-memory files that no live process uses.

    ``fastdds shm clean`` removes the zombie ports only; a SIGKILLed node also leaves its
    segments and semaphores (``fastrtps_*``, ``sem.fastrtps_*``). Files younger than
    ``min_age_s`` are kept: another test session may be creating them right now.
    """
    if not os.path.isdir('/dev/shm'):
        return
    used = _in_use_shm()
    now = time.time()
    for name in os.listdir('/dev/shm'):
        path = os.path.join('/dev/shm', name)
        if not name.startswith(('fastrtps_', 'sem.fastrtps_')) or path in used:
            continue
        try:
            if now - os.stat(path).st_mtime >= min_age_s:
                os.unlink(path)
        except OSError:
            pass


@pytest.fixture(scope='session', autouse=True)
def clean_fast_dds_shared_memory():
    """Remove the shared memory that killed node processes leave, before and after the tests."""
    exe = shutil.which('fastdds')

    def clean():
        if exe:
            subprocess.run([exe, 'shm', 'clean'], capture_output=True, timeout=60)
        _remove_dead_shm()
    clean()
    yield
    clean()

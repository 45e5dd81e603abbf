"""Fixtures of the integration tests: each test gets its own ROS domain kept to this machine."""

import itertools
import os
import shutil
import subprocess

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


@pytest.fixture(scope='session', autouse=True)
def clean_fast_dds_shared_memory():
    """Remove the shared memory that killed node processes leave, before and after the tests."""
    exe = shutil.which('fastdds')

    def clean():
        if exe:
            subprocess.run([exe, 'shm', 'clean'], capture_output=True, timeout=60)
    clean()
    yield
    clean()

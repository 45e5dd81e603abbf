"""Fixtures of the integration tests: each test gets its own ROS domain kept to this machine."""

import itertools
import os
import shutil
import subprocess

import pytest


def _first_domain():
    # each pytest-xdist worker (gw0, gw1, ...) takes its own block of 20 domains, so two tests
    # running at once never share one; without xdist a block from the process id
    worker = os.environ.get('PYTEST_XDIST_WORKER', '')
    if worker.startswith('gw') and worker[2:].isdigit():
        return 1 + 20 * (int(worker[2:]) % 5)
    return 1 + 20 * (os.getpid() % 5)


_BLOCK = _first_domain()
_DOMAINS = itertools.count()


@pytest.fixture
def domain_id(monkeypatch):
    """
    Return a fresh ROS domain id, set in the environment, discovery kept to localhost.

    No other test uses it, so the tests that run a harness themselves skip its check for a
    graph already in the domain (``check_domain=False``, 3.5 s each); that check has tests of
    its own.
    """
    dom = _BLOCK + next(_DOMAINS) % 20
    monkeypatch.setenv('ROS_DOMAIN_ID', str(dom))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    return dom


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

"""Fixtures of the integration tests: each test gets its own ROS domain kept to this machine."""

import itertools
import os

import pytest

_DOMAINS = itertools.count(20 + os.getpid() % 40)


@pytest.fixture
def domain_id(monkeypatch):
    """Return a fresh ROS domain id, set in the environment, discovery kept to localhost."""
    dom = next(_DOMAINS) % 100 + 1
    monkeypatch.setenv('ROS_DOMAIN_ID', str(dom))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    return dom

"""
pytest markers of the whole workspace, registered in one place.

* ``integration``: starts real node processes (each test in its own ROS domain);
* ``slow``: a pure test that takes more than a few seconds (long offline flights);
* ``unit``: everything else, given automatically: ``scripts/test.sh -m unit`` runs the fast
  tests in seconds.
"""

import pytest

MARKERS = {
    'unit': 'fast test of a pure core or helper (given to every test not marked otherwise)',
    'integration': 'starts real node processes in its own ROS domain',
    'slow': 'pure but takes more than a few seconds (long offline flights)',
}


def pytest_configure(config):
    """Register the markers."""
    for name, text in MARKERS.items():
        config.addinivalue_line('markers', '%s: %s' % (name, text))


def pytest_collection_modifyitems(config, items):
    """Mark every test that is neither integration nor slow as unit."""
    for item in items:
        if not any(item.get_closest_marker(m) for m in ('integration', 'slow')):
            item.add_marker(pytest.mark.unit)

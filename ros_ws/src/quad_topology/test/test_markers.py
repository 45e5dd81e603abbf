"""Unit tests of the formation's marker scene (quad_topology.markers)."""

import numpy as np
import pytest

from quad_topology.markers import FormationScene, colour

pytestmark = pytest.mark.unit


def test_the_scene_shows_vehicles_leader_estimates_edges_polygon_and_trails():
    offsets = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]
    s = FormationScene(3, offsets, trail_s=5.0, arrow_m=0.5)
    assert s.shapes() == []                       # nothing known yet: nothing drawn
    for k in range(0, 80):                        # 8 s at 10 Hz, one vehicle moving along x
        s.vehicle(1, k * 100_000_000, [0.1 * k, 0.0, 1.0], np.eye(3))
    s.vehicle(2, 0, [0.0, 2.0, 1.0], np.eye(3)[:, [1, 0, 2]])
    s.leader_at([0.0, 0.0, 1.0])
    s.estimate(3, [0.0, 0.1, 1.0])
    s.graph([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]])      # 0 -> 1 -> 2 -> 3
    by = {}
    for sh in s.shapes():
        by.setdefault(sh.ns, []).append(sh)
    arrow = by['vehicles'][0]
    assert np.allclose(arrow.points[1] - arrow.points[0], [0.5, 0.0, 0.0])   # body x axis
    assert np.allclose(by['vehicles'][1].points[1] - by['vehicles'][1].points[0], [0, 0.5, 0])
    assert by['leader'][0].rgb == (1.0, 1.0, 1.0) and by['estimates'][0].rgb == colour(3)
    # polygon: leader + offsets, closed
    assert np.allclose(by['formation'][0].points[0], [1.0, 0.0, 1.0])
    assert np.allclose(by['formation'][0].points[-1], by['formation'][0].points[0])
    # the digraph's arrows run from sender to receiver; agent 3 has no pose, its edge waits
    assert s.edges() == [(0, 1), (1, 2), (2, 3)]
    assert [(list(a.points[0]), list(a.points[1])) for a in by['graph']] == [
        ([0.0, 0.0, 1.0], [7.9, 0.0, 1.0]), ([7.9, 0.0, 1.0], [0.0, 2.0, 1.0])]
    # trails: the last 5 s only
    trail = by['trails'][0].points
    assert len(trail) == 51 and trail[0][0] == pytest.approx(2.9)
    # a switch replaces the arrows
    s.graph([[0, 0, 0, 1], [1, 0, 0, 0], [1, 0, 0, 0]])
    assert s.edges() == [(3, 1), (0, 2), (0, 3)]

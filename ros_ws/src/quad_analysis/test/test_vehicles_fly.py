"""Vehicle files in the formation: five Crazyflies fly it offline and meet its floors."""

import os

import pytest

from quad_analysis.metrics import FORMATION_FLOORS, collisions, formation_metrics
from quad_offline.lockstep import run_formation
from quad_topology.formation_config import load_formation, with_vehicle

CONFIG = os.path.join(os.path.dirname(__file__), '..', '..', 'quad_topology', 'config')


@pytest.mark.slow
def test_five_crazyflies_fly_the_formation_within_its_floors_without_a_collision():
    """
    ``formation_crazyflie2.yaml``: the floors of the default file, unchanged; no collision.

    Slow: one 20 s offline formation flight (about 4 s here).
    """
    cfg = load_formation(os.path.join(CONFIG, 'formation_crazyflie2.yaml'))
    assert cfg.vehicle['vehicle'] == 'crazyflie2' and cfg.vehicle['mass_kg'] == 0.027
    log = run_formation(cfg, 20.0)
    m = formation_metrics(log, cfg.offsets)
    assert max(m['formation_error_rms_10_20s_m']) <= FORMATION_FLOORS['offline_formation_rms_m']
    assert m['max_estimate_error_after_3s_m'] < FORMATION_FLOORS['estimate_within_5cm_by_3s']
    # the vehicle's limits hold: at most its thrust, never a collision
    assert m['thrust_max_n'] <= cfg.vehicle['max_thrust_n']
    assert collisions(log, cfg.vehicle['collision_radius_m']) == []
    assert m['min_separation_m'] > 2 * cfg.vehicle['collision_radius_m']


def test_the_thesis_start_would_collide_with_crazyflies():
    """The default file's initial positions: agents 1 and 2 meet at once as Crazyflies."""
    cfg = with_vehicle(load_formation(os.path.join(CONFIG, 'formation.yaml')), 'crazyflie2')
    assert cfg.vehicle['collision_radius_m'] == 0.063
    log = run_formation(cfg, 0.5)
    first = collisions(log, cfg.vehicle['collision_radius_m'])[0]
    assert first['agents'] == [1, 2] and first['t_s'] < 0.5

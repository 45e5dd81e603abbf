"""Formation config validation and the offline formation floors."""

import os

import numpy as np
import pytest
import yaml

from quad_analysis.metrics import formation_metrics
from quad_bringup.scenario import formation_config as load_formation
from quad_core.config import ConfigError
from quad_offline.lockstep import run_formation
from quad_topology.formation_config import gain_warnings

CONFIG = os.path.join(os.path.dirname(__file__), '..', '..', 'quad_topology', 'config',
                      'formation.yaml')


def _doc():
    with open(CONFIG) as f:
        return yaml.safe_load(f)


def _write(tmp_path, doc):
    p = tmp_path / 'formation.yaml'
    p.write_text(yaml.safe_dump(doc))
    return str(p)


def test_default_config_loads_without_warnings():
    cfg = load_formation(CONFIG)
    assert cfg.n == 5 and len(cfg.graphs) == 2
    assert gain_warnings(cfg) == []


@pytest.mark.parametrize('mutate,msg', [
    (lambda d: d.pop('graphs'), "missing key 'graphs'"),
    (lambda d: d['estimator'].pop('beta1'), "missing key 'estimator.beta1'"),
    (lambda d: d['agents'].__setitem__('offsets_m', [[0, 0, 0]] * 4),
     r"'agents.offsets_m' must have shape \(5, 3\)"),
    (lambda d: d['graphs'][0].pop(), 'graph 1: adjacency must be 5 x 6'),
    (lambda d: d['initial_estimates']['position_m'][2].__setitem__(1, float('nan')),
     "'initial_estimates.position_m' has NaN"),
    (lambda d: d['estimator'].__setitem__('alpha1', -1.0), "'estimator.alpha1' must be"),
    (lambda d: d['graphs'][1].__setitem__(2, [0, 0, 0, 0, 0, 0]),
     r'graph 2: the leader does not reach agent\(s\) 3'),
    (lambda d: d['leader'].__setitem__('trajectory', 'nope'), 'leader.trajectory'),
])
def test_bad_config_names_the_problem(tmp_path, mutate, msg):
    doc = _doc()
    mutate(doc)
    with pytest.raises(ConfigError, match=msg):
        load_formation(_write(tmp_path, doc))


def test_low_gain_is_warned(tmp_path):
    doc = _doc()
    doc['estimator']['beta1'] = 3.0
    warns = gain_warnings(load_formation(_write(tmp_path, doc)))
    assert len(warns) == 1 and 'beta1' in warns[0]


@pytest.mark.slow
def test_offline_formation_floors():
    cfg = load_formation(CONFIG)
    log = run_formation(cfg, 20.0)
    m = formation_metrics(log, cfg.offsets)
    assert m['max_estimate_error_after_3s_m'] < 0.05
    assert max(m['formation_error_rms_10_20s_m']) <= 0.02
    assert m['graph_switches'] == 20
    assert m['thrust_min_n'] > 0.0
    assert np.all(np.isfinite(log['p']))


@pytest.mark.parametrize('vehicle, physics', [
    ('crazyflie2', None), (None, 'mujoco'), ('crazyflie2', 'mujoco'), (None, None)])
def test_the_run_folders_file_flies_what_the_command_line_chose(tmp_path, vehicle, physics):
    """``--vehicle``/``--physics``: the run folder's formation.yaml loads to the graph's own."""
    from quad_bringup.formation_flight import FlightOptions, write_flown_file
    from quad_bringup.graph import formation_graph
    opts = FlightOptions(config=CONFIG, vehicle=vehicle, physics=physics)
    flown = str(tmp_path / 'formation.yaml')
    write_flown_file(CONFIG, flown, opts)
    graph = formation_graph(CONFIG, 1.0, 0.0, vehicle=vehicle, physics=physics)
    again = formation_graph(flown, 1.0, 0.0)
    assert again.config['cfg'].vehicle == graph.config['cfg'].vehicle
    assert again.config['cfg'].vehicle.get('vehicle') == (vehicle or 'thesis_ch3')
    assert again.config['cfg'].vehicle.get('physics', 'native') == (physics or 'native')
    doc = _doc()
    doc.pop('vehicle')
    with open(flown) as f:
        kept = yaml.safe_load(f)
    kept.pop('vehicle')
    assert kept == doc                      # (the rest of the file as given)


def test_the_flown_vehicle_section_keeps_the_engine_of_the_file_when_only_the_vehicle_changes():
    """A new vehicle keeps the file's ``physics`` (as ``with_vehicle``), not its numbers."""
    from quad_topology.formation_config import flown_vehicle_section as flown
    assert flown('thesis_ch3') == 'thesis_ch3'
    assert flown('thesis_ch3', vehicle='crazyflie2') == {'name': 'crazyflie2'}
    section = {'name': 'thesis_ch3', 'physics': 'mujoco', 'mass_kg': 2.0}
    assert flown(section, vehicle='crazyflie2') == {'name': 'crazyflie2', 'physics': 'mujoco'}
    assert flown(section, physics='native') == dict(section, physics='native')
    assert flown(section, 'crazyflie2', 'native') == {'name': 'crazyflie2', 'physics': 'native'}
    assert flown(None, physics='mujoco') == {'physics': 'mujoco'}
    assert section['physics'] == 'mujoco'       # the given section is not changed

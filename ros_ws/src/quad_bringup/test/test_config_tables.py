"""Every shipped YAML file against the parameter tables, and the table checks themselves."""

import glob
import os

import pytest
import yaml

from quad_bringup.scenario import formation_config
from quad_control.factory import node_table
from quad_core.config import ConfigError, check_values, node_params, param_sections
from quad_estimator.params import ESTIMATOR_PARAMS
from quad_recorder.recorder_node import RECORDER_PARAMS
from quad_sim.params import CLOCK_PARAMS, SIM_PARAMS, simulator_from_params
from quad_topology.leader_node import LEADER_PARAMS
from quad_topology.topology_node import TOPOLOGY_PARAMS

SRC = os.path.join(os.path.dirname(__file__), '..', '..')
TABLES = {'sim_node': SIM_PARAMS, 'sim_clock': CLOCK_PARAMS, 'controller_node': node_table(),
          'estimator_node': ESTIMATOR_PARAMS, 'leader_node': LEADER_PARAMS,
          'topology_node': TOPOLOGY_PARAMS, 'recorder': RECORDER_PARAMS}
# the formation file and the host plans (test_hosts.py) are not parameter files
PARAM_FILES = sorted(f for f in glob.glob(os.path.join(SRC, '*', 'config', '*.yaml'))
                     if not os.path.basename(f).startswith('formation')
                     and not os.path.basename(f).startswith('hosts_'))


def check_file(path):
    """Check every section of a parameter file against the table of its node."""
    for key, params in param_sections(path).items():
        node = key.strip('/').split('/')[-1]
        if node not in TABLES:
            raise ConfigError('%s: section %r names no node of this workspace' % (path, key))
        check_values(TABLES[node], params, '%s [%s]' % (path, key))


@pytest.mark.parametrize('path', PARAM_FILES, ids=os.path.basename)
def test_shipped_parameter_file_matches_the_tables(path):
    check_file(path)


def test_shipped_formation_file_loads():
    cfg = formation_config(os.path.join(SRC, 'quad_topology', 'config', 'formation.yaml'))
    assert cfg.n == 5


def test_every_shipped_file_is_checked():
    assert {os.path.basename(f) for f in PARAM_FILES} == {
        'sim.yaml', 'lqr.yaml', 'adaptive.yaml', 'chapter2.yaml', 'chapter3.yaml',
        'chapter3_rest.yaml'}


@pytest.mark.parametrize('section,mutate,msg', [
    ('/**/sim_node', lambda p: p.__setitem__('mass_kgg', 1.0), "unknown parameter 'mass_kgg'"),
    ('/**/sim_node', lambda p: p.__setitem__('mass_kg', 'heavy'), "'mass_kg' must be of type"),
    ('/**/sim_node', lambda p: p.__setitem__('mass_kg', -1.0), "'mass_kg' = -1.0 is out of"),
    ('/**/sim_node', lambda p: p.__setitem__('inertia_kgm2', [1.0, 1.0]),
     "'inertia_kgm2' must have 3 elements"),
    ('/**/sim_clock', lambda p: p.__setitem__('odom_topics', [1, 2]),
     "'odom_topics' must be a list of str"),
    ('/**/controller_node', lambda p: p.__setitem__('lqr', {'q_pos': -1.0}),
     r"'lqr.q_pos' = -1.0 is out of range"),
])
def test_bad_file_names_the_file_and_key(tmp_path, section, mutate, msg):
    with open(os.path.join(SRC, 'quad_bringup', 'config', 'chapter2.yaml')) as f:
        doc = yaml.safe_load(f)
    doc.setdefault(section, {'ros__parameters': {}})
    mutate(doc[section]['ros__parameters'])
    p = tmp_path / 'bad.yaml'
    p.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError, match=msg) as err:
        check_file(str(p))
    assert 'bad.yaml' in str(err.value)


def test_section_matching_follows_rcl():
    files = [os.path.join(SRC, 'quad_sim', 'config', 'sim.yaml'),
             os.path.join(SRC, 'quad_bringup', 'config', 'chapter3.yaml')]
    p = node_params(files, 'sim_node')
    assert p['vehicle'] == 'thesis_ch3' and p['max_torque_nm'] == 20.0   # later file wins
    assert p['physics_rate_hz'] == 1000.0
    assert 'rate_hz' not in p                                            # the clock's section


def test_offline_simulator_uses_the_table_defaults():
    sim = simulator_from_params({})
    d = {p.name: p.default for p in SIM_PARAMS}
    assert sim.vehicle.mass_kg == d['mass_kg'] and sim.dt_ns == 1_000_000
    # the vehicle file gives the vehicle's defaults, an explicit value wins
    cf = simulator_from_params({'vehicle': 'crazyflie2', 'max_thrust_n': 0.7}).vehicle
    assert (cf.mass_kg, cf.max_thrust_n, cf.max_torque_nm) == (0.027, 0.7, 0.0075)
    with pytest.raises(ConfigError, match="vehicle 'nope': no such vehicle"):
        simulator_from_params({'vehicle': 'nope'})
    with pytest.raises(ConfigError, match='motor_cutoff_s'):
        simulator_from_params({'command_timeout_s': 2.0, 'motor_cutoff_s': 1.0})


#: the packages' own parameter files: they restate the code's defaults (so that a user sees
#: every parameter in one file), and must restate them exactly; the scenario files
#: (chapter2.yaml, ...) hold what differs
DEFAULT_FILES = ('sim.yaml', 'lqr.yaml', 'adaptive.yaml')


@pytest.mark.parametrize('name', DEFAULT_FILES)
def test_a_package_defaults_file_restates_the_code_defaults_exactly(name):
    (path,) = [f for f in PARAM_FILES if os.path.basename(f) == name]
    differ = []
    for key, params in param_sections(path).items():
        table = {p.name: p for p in TABLES[key.strip('/').split('/')[-1]]}
        for k, v in params.items():
            default = table[k].default
            same = (list(v) == list(default)) if isinstance(v, (list, tuple)) else v == default
            if not same:
                differ.append('%s %s: %r (code: %r)' % (key, k, v, default))
    assert not differ, '%s restates defaults that differ from the code:\n%s' % (
        name, '\n'.join(differ))

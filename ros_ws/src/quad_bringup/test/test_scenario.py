"""A single-vehicle scenario: one typed value that the graph and the offline run both take."""

import pytest

from quad_bringup.chapter3_scenario import files_for, scenario_for
from quad_bringup.graph import single_vehicle_graph
from quad_bringup.scenario import Scenario, scenario_files
from quad_core.config import ConfigError, node_params


def test_named_scenario_takes_its_own_files_and_overrides_win_over_them():
    s = Scenario('chapter3')
    assert s.files == tuple(scenario_files('chapter3'))
    sp, cp = s.params()
    assert sp == node_params(s.files, 'sim_node')
    assert cp == node_params(s.files, 'controller_node')
    t = s.with_params(sim={'mass_kg': 1.5}, controller={'controller': 'lqr'})
    sp2, cp2 = t.params()
    assert sp2['mass_kg'] == 1.5 and 'mass_kg' not in sp and cp2['controller'] == 'lqr'
    assert sp['vehicle'] == sp2['vehicle'] == 'thesis_ch3'      # (its file gives the rest)
    assert s.params() == (sp, cp)                  # the original is left as it was
    u = t.with_params(controller={'controller': 'robust_adaptive'})
    assert u.controller == {'controller': 'robust_adaptive'} and u.sim == {'mass_kg': 1.5}
    assert Scenario.of('chapter2') == Scenario('chapter2') and Scenario.of(t) is t


def test_unknown_scenario_is_refused_by_name():
    with pytest.raises(ConfigError, match="'formation'"):
        Scenario('formation')


def test_graph_runs_the_scenario_it_was_given():
    s = scenario_for('saturated_robust_adaptive', 'rest').with_params(sim={'mass_kg': 1.25})
    assert list(s.files) == files_for('rest')
    g = single_vehicle_graph(s, 5.0, 0.0)
    assert g.config['scenario'] is s and g.scenario == 'chapter3'
    by = {n.name: n for n in g.nodes}
    assert by['sim'].params['mass_kg'] == 1.25
    assert by['controller'].params['controller'] == 'saturated_robust_adaptive'
    assert by['sim'].params_files == list(s.files)

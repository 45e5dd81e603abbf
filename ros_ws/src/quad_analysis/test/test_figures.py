"""The formation figures for any number of agents (quad_analysis.formation_report), from arrays."""

import numpy as np
import pytest

from quad_analysis.formation_report import plot_engines, plot_report, plot_timeline
from quad_analysis.plotting import AGENTS_IN_FULL, agent_colors, agent_label

pytestmark = pytest.mark.unit


def _log(n, samples=201):
    t = np.linspace(0.0, 2.0, samples)
    rng = np.random.default_rng(n)
    p0 = np.stack([np.sin(t), np.cos(t), 1.0 + 0.1 * t], 1)
    off = rng.uniform(-2.0, 2.0, (n, 3))
    p = p0[:, None] + off[None] + 0.01 * rng.normal(size=(samples, n, 3))
    return {'t': t, 'p': p, 'p0': p0, 'est_p': p - off[None], 'psi0': 0.1 * t,
            'est_psi': np.tile(0.1 * t[:, None], (1, n)),
            'att_err': 0.001 * rng.normal(size=(samples, n, 3))}, off


@pytest.mark.parametrize('n', [1, 5, 12, 64])
def test_every_figure_is_drawn_for_any_number_of_agents(n, tmp_path):
    log, off = _log(n)
    # (the offline run's lines too where they are listed: up to 10 agents; past that only
    # the graph's, which is what a legend beside the axes has to hold)
    paths = plot_report(log, log if n <= AGENTS_IN_FULL else None, off, str(tmp_path))
    assert len(paths) == 5
    plot_timeline(log, off, [{'t_s': 1.0, 'node': 'estimator3', 'what': 'killed'}],
                  str(tmp_path / 'timeline.png'))
    native = dict(log, p=log['p'] + 1e-4)
    paths.append(plot_engines(log, native, off, str(tmp_path / 'engines.png')))
    for p in paths + [str(tmp_path / 'timeline.png')]:
        assert (tmp_path / p.rsplit('/', 1)[-1]).stat().st_size > 5000


def test_each_agent_has_its_own_colour_and_the_default_file_keeps_its_own():
    for n in (1, 5, 10, 11, 20, 21, 64):
        colors = agent_colors(n)
        assert len(colors) == n
        assert len({str(c) for c in colors}) == n, n
    import matplotlib.pyplot as plt
    assert agent_colors(5) == plt.rcParams['axes.prop_cycle'].by_key()['color'][:5]


def test_past_ten_agents_only_the_first_run_is_listed():
    assert agent_label(3, 'offline', AGENTS_IN_FULL) == 'agent 4 (offline)'
    assert agent_label(3, 'offline', AGENTS_IN_FULL + 1, first_run=False) is None
    assert agent_label(3, 'graph', 64) == 'agent 4 (graph)'
    assert agent_label(0, None, 64) == 'agent 1'

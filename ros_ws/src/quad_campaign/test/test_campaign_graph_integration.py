"""
``runner: graph``: a campaign's run flown as a node graph gives the offline runner's row.

The same campaign file (a random digraph pair, 5 s) once offline and once with every run flown
by ``formation_flight`` in a free ROS domain: every metric is equal, and the graph run says it
equalled its offline twin (``graph_vs_offline_m`` 0).
"""

import textwrap

import pytest

from quad_campaign.cli import run_campaign

pytestmark = pytest.mark.integration

CAMPAIGN = '''
name: graph_runner
seed: 3
repeat: 1
duration_s: 5.0
runner: %s
axes: [{name: depths, generator: digraph_pair}]
metrics: [settle_s, thrust_min_n, thrust_max_n, max_depth%s]
'''


def test_a_graph_run_gives_the_offline_runs_numbers(tmp_path):
    rows = {}
    for runner, extra in (('offline', ''), ('graph', ', graph_vs_offline_m')):
        path = tmp_path / (runner + '.yaml')
        path.write_text(textwrap.dedent(CAMPAIGN % (runner, extra)))
        rows[runner], _ = run_campaign(str(path), str(tmp_path / runner), workers=1,
                                       progress=False)
    (off,), (graph,) = rows['offline'], rows['graph']
    assert graph['status'] == 'ok', graph['error']
    assert off['status'] == 'ok', off['error']
    assert graph['depths'] == off['depths']
    for k in ('settle_s', 'thrust_min_n', 'thrust_max_n', 'max_depth'):
        assert graph[k] == off[k], k
    assert graph['graph_vs_offline_m'] == 0.0

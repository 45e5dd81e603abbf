"""The relay stand-ins of the scaling benchmark flown beside the graph (real processes)."""

import pytest

from quad_bench.scaling import scaling_config

pytestmark = pytest.mark.integration


def test_the_relays_reproduce_the_graphs_message_pattern(tmp_path, domain_id):
    """
    The relays' deliveries per tick are the graph's, and every relay process completes.

    Slow: two 3 s flights of 19 processes (the 5-agent graph, then its relays).

    The relays stand in for every simulator, controller and estimator with the same
    subscriptions (one /clock subscription in a stepped node, the estimators' schedule with its
    subscriptions ahead of a switch, its /diagnostics once per second): the deliveries per tick
    are the graph's (averaged subscriber counts, so within 3 %), every recorded topic holds as
    many messages, and each relay process completes without a fault.
    """
    from quad_bench.scaling import fly, relay_graph
    from quad_bringup.graph import formation_graph
    from quad_recorder.bag import bag_topics
    path = scaling_config(5, str(tmp_path / 'f5.yaml'))
    rows = {}
    for kind in ('graph', 'relay'):
        run_dir = tmp_path / kind
        graph = formation_graph(path, 3.0, 0.0, bag_dir=str(run_dir / 'bag'))
        if kind == 'relay':
            relay_graph(graph)
        rows[kind] = fly(graph, str(run_dir), domain_id, timeout_s=120.0)
        assert rows[kind]['completed'], (kind, rows[kind]['faults'])
    g, r = rows['graph']['deliveries_per_tick'], rows['relay']['deliveries_per_tick']
    assert abs(g - r) <= 0.03 * g, (g, r)
    # every recorded topic carried as many messages (the estimators' last sample aside: the
    # node's estimate of the final tick), the nodes' /diagnostics among them
    counts = {kind: bag_topics(str(tmp_path / kind / 'bag')) for kind in rows}
    differ = {t: (n, counts['relay'].get(t)) for t, n in counts['graph'].items()
              if abs(n - counts['relay'].get(t, 0)) > 1}
    assert set(counts['graph']) == set(counts['relay']) and not differ, differ

"""The fault matrix as a campaign: its shipped file, its rows' metrics, its table (no flight)."""

from quad_bench import fault_matrix
from quad_campaign.campaign import expand, load_campaign
from quad_campaign.runners import base_document, metrics_of


def test_the_shipped_matrix_campaign_has_every_row_in_order():
    """The campaign file's fault axis lists :data:`ROWS`, and its runner gives its metrics."""
    c = fault_matrix.matrix_campaign(list(fault_matrix.ROWS), 20.0)
    assert c.runner == 'quad_bench.fault_matrix:fly_run'
    assert load_campaign(c.path).axes[0].spec == list(fault_matrix.ROWS)
    assert set(c.metrics) <= set(metrics_of(c)) == set(fault_matrix.CAMPAIGN_METRICS)
    runs = expand(fault_matrix.matrix_campaign(['kill sim', 'garbage'], 7.0), base_document(c))
    assert [r.spec['doc']['fault'] for r in runs] == ['kill sim', 'garbage']
    assert all(r.spec['duration_s'] == 7.0 for r in runs)


def _line(**kw):
    line = {'fault': 'kill sim', 'detected_after': '0.06', 'exit': 3, 'expected_exit': 3,
            'completed': True, 't_end_s': 20.0, 'in_formation_at_end': [1, 2, 4, 5],
            'floor': True, 'rejected': 0, 'bag_lost': {}, 'graph_vs_offline_m': 0.0,
            'formation_rms_10_20s_m': [0.01] * 5}
    line.update(kw)
    return line


def test_a_rows_metrics_and_its_table_line():
    """Wall and sim detection apart, words for the table, ``as_expected`` as ``main`` judges."""
    m = fault_matrix.row_metrics(_line())
    assert m['detected_after_wall_s'] == 0.06 and m['detected_after_sim_s'] is None
    assert m['as_expected'] == 'yes' and m['in_formation_at_end'] == '1,2,4,5'
    sim = fault_matrix.row_metrics(_line(detected_after='1.00 sim', exit=1, expected_exit=0,
                                         in_formation_at_end=None, graph_vs_offline_m=float(
                                             'nan'), bag_lost={'/quad1/odom': 2}))
    assert sim['detected_after_sim_s'] == 1.0 and sim['detected_after_wall_s'] is None
    assert sim['as_expected'] == 'no' and sim['graph_vs_offline_m'] is None
    assert sim['bag_lost'] == 2
    # (the clock's death ends the flight early, as expected)
    assert fault_matrix.row_metrics(_line(fault='kill clock', completed=False,
                                          floor=None))['as_expected'] == 'yes'
    table = fault_matrix.format_table([
        dict(m, fault='kill sim', status='ok', run=0),
        dict(sim, fault='second clock', status='ok', run=1),
        {'fault': 'garbage', 'status': 'timeout', 'error': 'past 600 s', 'run': 2}])
    assert '| kill sim | 0.06 | yes (3) | 4/5 [1, 2, 4, 5] | PASS | 0 | 0 | 0 |' in table
    assert '| second clock | 1.00 sim | yes (1 (expected 0)) | n/a (the bag ends at t=20.00 s)' \
        in table
    assert '| garbage | timeout: past 600 s |' in table


def test_the_newest_report_counts_whatever_order_the_bag_holds_them_in(monkeypatch):
    """
    Each node's reports are taken in the order of their stamps, not the bag's.

    A second /clock moves the recorder's ROS time, by which the bag is ordered, back and forth:
    a run's reports of 7 s and 6 s were read before its report of 5 s, and the matrix took
    that one, before the fault, as the last (0 rejected, 2026-12-24).
    """
    from types import SimpleNamespace as Msg

    def report(t_s, rejected):
        # (a diagnostic_msgs/DiagnosticArray's fields that bag_counts reads)
        return Msg(header=Msg(stamp=Msg(sec=t_s, nanosec=0)), status=[Msg(
            name='/quad1/sim_node', values=[
                Msg(key='rejected_ticks', value=str(rejected)),
                Msg(key='odometry_published', value='1'),
                Msg(key='odometry_newest_s', value='0.0')])])

    bag = [('/diagnostics', 0, report(6, 22)), ('/diagnostics', 0, report(7, 24)),
           ('/diagnostics', 0, report(5, 0))]
    monkeypatch.setattr(fault_matrix, 'read_messages', lambda path, topics: iter(bag))
    reports, stamps, end_ns = fault_matrix.bag_counts('bag', 1)
    assert [t for t, _ in reports['/quad1/sim_node']] == [5e9, 6e9, 7e9]
    assert fault_matrix.rejected_total(reports) == 24

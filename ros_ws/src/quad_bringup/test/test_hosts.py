"""Unit tests of host plans (quad_bringup.hosts)."""

import glob
import os

import pytest

from quad_bringup.graph import formation_graph
from quad_bringup.hosts import THREE_HOSTS, load_plan, plan_from_dict
from quad_core.config import ConfigError

pytestmark = pytest.mark.unit


@pytest.fixture(scope='module')
def graph():
    return formation_graph(None, 2.0, 0.0, bag_dir='/tmp/unused-bag')


def test_agent_ranges_place_every_process_of_those_agents(graph):
    plan = plan_from_dict({'hosts': THREE_HOSTS}, graph)
    assert plan.hosts['a'] == ['sim1', 'controller1', 'estimator1',
                               'sim2', 'controller2', 'estimator2']
    assert plan.host_of('estimator5') == 'b' and plan.report_host == 'ground'
    assert plan.ros_env() == {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET',
                              'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}     # no shared memory
    grouped = formation_graph(None, 2.0, 0.0, bag_dir='/tmp/unused-bag', layout='per-agent')
    assert plan_from_dict({'hosts': THREE_HOSTS}, grouped).hosts['b'] == ['agent3', 'agent4',
                                                                          'agent5']


@pytest.mark.parametrize('hosts, words', [
    ({'g': ['clock', 'leader', 'topology', 'recorder'], 'a': ['agent 1..4']}, 'sim5'),
    ({'g': ['clock', 'leader', 'topology', 'recorder', 'sim1'], 'a': ['agent 1..5']},
     'sim1 is placed twice'),
    ({'g': ['clock', 'leader', 'topology', 'recorder'], 'a': ['agent 1..6']}, 'no agent 6'),
    ({'g': ['clock', 'leader', 'topology', 'recorder'], 'a': ['agnt 1', 'agent 1..5']},
     "no node 'agnt 1'"),
    ({'g': ['clock', 'leader', 'topology'], 'a': ['agent 1..5', 'recorder']},
     'recorder must run on'),
])
def test_a_bad_plan_names_the_node_at_fault(graph, hosts, words):
    with pytest.raises(ConfigError, match=words):
        plan_from_dict({'hosts': hosts}, graph, 'p.yaml')


def test_server_discovery_needs_an_address_and_gives_the_clients_it(graph):
    with pytest.raises(ConfigError, match='discovery_server.address'):
        plan_from_dict({'hosts': THREE_HOSTS, 'discovery': 'server'}, graph)
    with pytest.raises(ConfigError, match='discovery must be one of'):
        plan_from_dict({'hosts': THREE_HOSTS, 'discovery': 'dns'}, graph)
    plan = plan_from_dict({'hosts': THREE_HOSTS, 'discovery': 'server',
                           'discovery_server': {'address': '10.0.0.1', 'port': 11888}}, graph)
    assert plan.server == ('ground', '10.0.0.1', 11888)
    xml = plan.participant_xml()
    assert '<discoveryProtocol>SUPER_CLIENT</discoveryProtocol>' in xml
    assert '<address>10.0.0.1</address><port>11888</port>' in xml and '<leaseDuration>' in xml
    assert plan.ros_env() == {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SYSTEM_DEFAULT',
                              'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'}
    assert 'quad_udp_localhost' not in xml
    with pytest.raises(ConfigError, match="no host 'c'"):
        plan.check_host('c')


def test_every_shipped_host_plan_places_the_default_formation(graph):
    plans = glob.glob(os.path.join(os.path.dirname(__file__), '..', 'config', 'hosts_*.yaml'))
    assert plans
    for path in plans:
        plan = load_plan(path, graph)
        assert plan.report_host == 'ground' and sum(map(len, plan.hosts.values())) == 19


def test_the_html_report_holds_every_figure_inline_and_the_verdict(tmp_path):
    import base64
    from html.parser import HTMLParser
    from quad_analysis.html_report import write_report
    png = base64.b64decode('iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR4nGNgYGD4'
                           'DwABBAEAwS2OUAAAAABJRU5ErkJggg==')
    for name in ('a.png', 'b.png'):
        (tmp_path / name).write_bytes(png)
    metrics = {'run_dir': str(tmp_path), 'graph': {'t_end_s': 20.0, 'rms': [0.01, None]},
               'offline': {'t_end_s': 20.0}, 'figures': [str(tmp_path / 'a.png'), 'b.png'],
               'faults': [{'t_s': 5.0, 'node': 'sim3', 'what': 'killed by SIGKILL <x>'}]}
    path = write_report(str(tmp_path), metrics, {'graph_formation_rms_m': 0.03}, False)

    class Page(HTMLParser):
        imgs, text = [], []

        def handle_starttag(self, tag, attrs):
            if tag == 'img':
                self.imgs.append(dict(attrs))

        def handle_data(self, data):
            self.text.append(data)
    page = Page()
    page.feed(open(path).read())
    assert [i['alt'] for i in page.imgs] == ['a.png', 'b.png']
    assert all(base64.b64decode(i['src'].split(',', 1)[1]) == png for i in page.imgs)
    text = ' '.join(page.text)
    assert 'FAIL' in text and 'killed by SIGKILL <x>' in text and '0.01; n/a' in text


def test_the_terminals_plan_gives_each_agent_its_own_host(graph):
    from quad_bringup.hosts import TERMINALS
    plan = load_plan(TERMINALS, graph)
    assert plan.hosts['ground'] == ['topology', 'leader', 'recorder', 'clock']
    assert plan.hosts['agent4'] == ['sim4', 'controller4', 'estimator4']
    # this host alone, over UDP on 127.0.0.1 (the profile's: rmw's LOCALHOST set-up would add
    # shared memory)
    assert plan.ros_env() == {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SYSTEM_DEFAULT'}
    xml = plan.participant_xml()
    assert '<transport_id>quad_udp_localhost</transport_id>' in xml and '<leaseDuration>' in xml
    assert '<initialPeersList>' in xml and 'SHM' not in xml

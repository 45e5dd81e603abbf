"""The fault policy's decisions (quad_bringup.supervision), from facts: no process, no ROS."""

import signal

import pytest

from quad_bringup.graph import formation_graph
from quad_bringup.supervision import Supervisor, describe_exit
from quad_core.errors import ProcessDied

pytestmark = pytest.mark.unit


class _Observer:
    def __init__(self):
        self.t_ns, self.gone, self.back = 3_000_000_000, [], []

    def node_gone(self, spec):
        self.gone.append(spec.name)

    def node_back(self, spec):
        self.back.append(spec.name)


def _sup(**kw):
    graph = formation_graph(None, 5.0, 0.0, bag_dir='bag')
    obs = _Observer()
    return Supervisor(graph, obs, lambda: 1.5, **kw), obs


def _whats(sup):
    return [(f['node'], f['what']) for f in sup.faults]


def test_an_exit_is_recorded_once_with_its_nodes_gone():
    sup, obs = _sup()
    statuses = {'clock': None, 'estimator3': -signal.SIGKILL, 'sim3': None}
    dead = sup.new_exits(statuses)
    assert dead == ['estimator3']
    assert sup.exited(dead, statuses) == []                 # no respawn asked
    assert _whats(sup) == [('estimator3', 'killed by SIGKILL')]
    assert sup.faults[0]['t_s'] == 3.0 and sup.faults[0]['wall_s'] == 1.5
    assert sup.gone == {'/quad3/estimator_node'} and obs.gone == ['estimator3']
    assert sup.new_exits(statuses) == []                    # recorded once
    assert sup.new_exits({'clock': 0}) == []                # the clock's exit is the end


def test_strict_refuses_an_unasked_exit_but_not_an_asked_one():
    sup, _ = _sup(strict=True)
    with pytest.raises(ProcessDied, match=r"\['sim2'\] exited early:\nlast words"):
        sup.exited(['sim2'], {'sim2': 1}, lambda n: 'last words')
    assert sup.faults == []
    sup.signal_sent('sim2', signal.SIGTERM)
    sup.exited(['sim2'], {'sim2': -signal.SIGTERM})
    assert _whats(sup) == [('sim2', 'killed by SIGTERM')]


def test_respawn_starts_nodes_again_and_they_are_back_by_a_new_endpoint_only():
    sup, obs = _sup(respawn=True)
    statuses = {'estimator3': -9, 'recorder': -9, 'controller2': 1}
    again = sup.exited(sup.new_exits(statuses), statuses)
    assert sorted(again) == ['controller2', 'estimator3']  # never the recorder (its bag)
    sup.respawned('estimator3', 4242, {b'old'})
    assert _whats(sup)[-1] == ('estimator3', 'respawned (pid 4242)')
    assert sup.new_exits({'estimator3': None}) == []
    # the dead process's endpoint still listed: not back
    assert not sup.publishing('estimator3', True, {b'old'})
    assert '/quad3/estimator_node' in sup.gone
    assert sup.publishing('estimator3', True, {b'old', b'new'})
    assert _whats(sup)[-1] == ('estimator3', 'back (its nodes publish again)')
    assert '/quad3/estimator_node' not in sup.gone and obs.back == ['estimator3']
    assert sup.respawning == {}
    # a respawned process that dies again is a death again, not "back"
    sup.respawned('controller2', 4243, set())
    assert not sup.publishing('controller2', False, set()) and sup.respawning == {}
    assert sup.new_exits({'controller2': 1}) == ['controller2']


def test_a_remote_process_leaves_once_and_comes_back_once():
    sup, obs = _sup()
    spec = sup.graph.node('sim4')
    assert not sup.remote(spec, False, 'b')                 # never seen: nothing to say
    assert not sup.remote(spec, True, 'b')
    assert sup.remote(spec, False, 'b') and not sup.remote(spec, False, 'b')
    assert sup.gone == {'/quad4/sim_node'}
    assert sup.remote(spec, True, 'b') and not sup.remote(spec, True, 'b')
    assert _whats(sup) == [('sim4', 'left the graph (host b unreachable or dead)'),
                           ('sim4', 'back in the graph (host b)')]
    assert sup.gone == set() and obs.gone == obs.back == ['sim4']


def test_stopped_and_continued_are_recorded_at_each_change():
    sup, _ = _sup()
    for stopped in (False, True, True, False, False):
        sup.stop_state('estimator4', stopped)
    assert _whats(sup) == [('estimator4', 'stopped (SIGSTOP): hung'),
                           ('estimator4', 'continued (SIGCONT)')]


@pytest.mark.parametrize('status,t_ns,what', [
    (0, 5_000_000_000, None),
    (0, 3_000_000_000, 'exited with status 0 before the end of the run: the run ends'),
    (0, None, 'exited with status 0 before the end of the run: the run ends'),
    (-signal.SIGKILL, 5_000_000_000, 'killed by SIGKILL: the run ends'),
    (2, 5_000_000_000, 'exited with status 2: the run ends'),
])
def test_the_clock_ends_the_run_and_only_an_early_or_failed_end_is_a_fault(status, t_ns, what):
    sup, _ = _sup()
    sup.clock_ended(status, t_ns, 4_900_000_000)
    assert _whats(sup) == ([] if what is None else [('clock', what)])


def test_exits_in_words():
    assert describe_exit(-signal.SIGSTOP) == 'killed by SIGSTOP'
    assert describe_exit(-200) == 'killed by signal 200'
    assert describe_exit(3) == 'exited with status 3'

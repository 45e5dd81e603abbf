"""
Integration: the real node executables as separate processes, each test in its own domain.

Every graph is a description (:mod:`quad_bringup.graph`) run by the harness
(:mod:`quad_bringup.harness`), which starts the processes as ``ros2 run`` would and stops them
when the ``with`` block ends, also when an assertion fails.
"""

import re
import subprocess

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry

from quad_bringup.graph import GraphSpec, NodeSpec
from quad_bringup.harness import Harness, Observer
from quad_bringup.procs import isolated_env
from quad_bringup.scenario import scenario_files
from quad_bringup.single import fly_graph, fly_offline
from quad_core import names
from quad_core.msgs import fill_wrench, odometry_to_state
from quad_core.qos import COMMAND_QOS, STATE_QOS

pytestmark = pytest.mark.integration


def test_graph_flies_ten_seconds_in_lockstep(domain_id, tmp_path):
    """
    The Chapter 2 graph flies 10 s in lock-step, every period seen, equal to offline.

    Slow: 10 s of sim time as fast as the graph goes, beside the offline run.
    """
    obs, run, h, graph = fly_graph('chapter2', 10.0, 0.0, str(tmp_path), domain_id,
                                   progress=False)
    assert run.clock_status == 0, h.log_text('clock')
    t, p, psi, thrust = obs.arrays()
    # every control period of 10 s at 100 Hz, both directions
    assert len(obs.odom) == 1001 and len(obs.cmd) == 1001
    assert np.allclose(np.diff(t), 0.01)
    traj = obs.reference
    err = np.linalg.norm(p - np.array([traj.sample(x).p for x in t]), axis=1)
    assert err[0] > 0.9 and err[100] < err[0] and err[-1] < 1e-3
    assert thrust.min() > 0.0
    log, _, _ = fly_offline(graph.config['scenario'], 10.0)
    assert np.abs(log['p'] - p).max() < 1e-9     # lock-step: the graph reproduces offline
    clock_log = h.log_text('clock')
    assert re.search(r'real-time factor [0-9.]+, late ticks 0', clock_log), clock_log
    assert 'rejected non-finite 0' in h.log_text('sim')
    # the stop order is the one written in quad_bringup.graph: clock first, recorder last
    assert graph.stop_groups()[0] == ['clock']


def _sim_and_clock(sim_params, clock_params):
    files = scenario_files('chapter2')
    sim = NodeSpec('sim', 'quad_sim', 'sim_node', role='sim', namespace='/quad1',
                   params_files=files, params=dict({'lockstep': False}, **sim_params))
    clock = NodeSpec('clock', 'quad_sim', 'sim_clock', role='clock', params_files=files,
                     use_sim_time=False, params=dict(
                         {'wait_for_topics': ['/quad1/odom', names.HARNESS_READY]},
                         **clock_params))
    return GraphSpec('test', [sim, clock], clock_params.get('duration_s', 0.0), 0.0, False, [],
                     ['/quad1'])


def _start_sim_and_clock(sim_params, rtf=1.0):
    return _sim_and_clock(sim_params, {'lockstep': False, 'real_time_factor': rtf})


class _Pilot(Observer):
    """Records odometry, sends commands (from the harness node)."""

    def __init__(self, publish=True):
        self.states = {}
        self.publish = publish

    def attach(self, node):
        self.node = node
        self.pub = node.create_publisher(WrenchStamped, '/quad1/cmd_wrench', COMMAND_QOS) \
            if self.publish else None
        return [node.create_subscription(Odometry, '/quad1/odom', self.on_odom, STATE_QOS)]

    def on_odom(self, msg):
        t_ns, s = odometry_to_state(msg)
        self.states[t_ns] = s

    @property
    def t_ns(self):
        return max(self.states) if self.states else None

    def latest(self):
        return self.t_ns

    def send(self, thrust, torque=(0.0, 0.0, 0.0)):
        self.last_sent = self.latest() or 0
        self.pub.publish(fill_wrench(WrenchStamped(), self.last_sent, thrust, torque, 'b'))


def test_bad_commands_are_rejected_and_counted(domain_id, tmp_path):
    pilot = _Pilot()
    graph = _start_sim_and_clock({})
    with Harness(graph, str(tmp_path), domain_id, pilot, progress=False,
                 check_domain=False) as h:
        assert h.spin_until(lambda: len(pilot.states) > 20, 30.0)
        hover = 3.5 * 9.81
        pilot.send(float('nan'))
        pilot.send(hover, (0.0, float('inf'), 0.0))
        pilot.send(-3.0)
        t_neg = pilot.latest()
        end = t_neg + 300_000_000
        while pilot.latest() < end:
            pilot.send(hover)
            h.spin_until(lambda: False, 0.02)
    assert h.left_behind == []          # its context torn down once its processes had left
    log = h.log_text('sim')
    assert 'rejected non-finite command (2 so far)' in log, log
    assert 'negative thrust clamped to 0 (1 so far)' in log, log
    assert 'rejected non-finite 2, negative thrust clamped 1' in log, log
    assert all(np.all(np.isfinite(s.p)) for s in pilot.states.values())


def test_lost_commands_failsafe_then_motors_off(domain_id, tmp_path):
    graph = _start_sim_and_clock({'command_timeout_s': 0.2, 'motor_cutoff_s': 0.8,
                                  'initial_position_m': [0.0, 0.0, 5.0]}, rtf=2.0)
    pilot = _Pilot()
    with Harness(graph, str(tmp_path), domain_id, pilot, progress=False,
                 check_domain=False) as h:
        assert h.spin_until(lambda: len(pilot.states) > 5, 30.0)
        t_stop = pilot.latest() + 500_000_000
        while pilot.latest() < t_stop:
            pilot.send(3.5 * 9.81 * 1.1)            # climbing gently
            h.spin_until(lambda: False, 0.01)
        pilot.node.destroy_publisher(pilot.pub)
        t_stop = pilot.last_sent        # the stamp of the last command: ages count from it
        assert h.spin_until(lambda: pilot.latest() > t_stop + 2_000_000_000, 30.0)
    log = h.log_text('sim')
    modes = re.findall(r'input mode: (\w+)', log)
    assert modes[-3:] == ['command', 'failsafe_hold', 'motors_off'], log
    ts = sorted(pilot.states)
    vz = {t: pilot.states[t].v[2] for t in ts}

    def v_at(dt_s):
        return vz[min(ts, key=lambda t: abs(t - (t_stop + int(dt_s * 1e9))))]
    # holding (timeout 0.2 s, cut-off 0.8 s): vertical speed constant; then free fall
    assert abs(v_at(0.3) - v_at(0.7)) < 0.02
    assert (v_at(1.9) - v_at(1.4)) == pytest.approx(-9.81 * 0.5, abs=0.15)


@pytest.mark.parametrize('pkg,exe,params,key', [
    ('quad_sim', 'sim_node', {'mass_kg': -1.0}, 'mass_kg'),
    ('quad_sim', 'sim_node', {'inertia_kgm2': [0.1, 0.1]}, 'inertia_kgm2'),
    ('quad_sim', 'sim_node', {'physics_rate_hz': 3.0}, 'physics_rate_hz'),
    ('quad_control', 'controller_node', {'trajectory': 'nope'}, 'trajectory'),
    ('quad_control', 'controller_node', {'controller': 'pid'}, 'controller'),
    ('quad_control', 'controller_node', {'max_tilt_rad': 1.6}, 'max_tilt_rad'),
    ('quad_control', 'controller_node',
     {'controller': 'saturated_robust_adaptive', 'saturated.m1': 4.0}, 'm1 + m2'),
    ('quad_control', 'controller_node',
     {'controller': 'robust_adaptive', 'mass_min_kg': 1.5}, 'mass_min_kg'),
    ('quad_control', 'controller_node',
     {'controller': 'robust_adaptive', 'robust_adaptive.k3': -1.0}, 'robust_adaptive.k3'),
])
def test_bad_parameter_stops_node_naming_it(domain_id, pkg, exe, params, key):
    argv = NodeSpec('bad', pkg, exe, namespace='/quad1', params=params).argv()
    r = subprocess.run(argv, env=isolated_env(domain_id), capture_output=True, text=True,
                       timeout=60)
    assert r.returncode != 0
    out = r.stdout + r.stderr
    assert key in out and 'Traceback' not in out, out


def test_first_command_may_come_later_than_lockstep_wait(domain_id, tmp_path):
    """
    Start-up discovery can be slow: the first command waits longer than the others.

    The first command gets ``start_wait_s`` (also while no command publisher is discovered
    yet), later ones ``lockstep_wait_s``.
    """
    graph = _sim_and_clock({'lockstep': True, 'lockstep_wait_s': 1.0, 'start_wait_s': 30.0},
                           {'lockstep': True, 'real_time_factor': 0.0, 'duration_s': 0.5,
                            'odom_topics': ['/quad1/odom']})
    pilot = _Pilot(publish=False)                  # the controller is not there yet
    hover = 3.5 * 9.81
    with Harness(graph, str(tmp_path), domain_id, pilot, progress=False,
                 check_domain=False) as h:
        assert h.spin_until(lambda: 0 in pilot.states, 30.0)
        h.spin_until(lambda: False, 2.5)                 # no commander for 2.5 s
        assert pilot.latest() == 0                        # the simulator waited for it
        pilot.pub = pilot.node.create_publisher(WrenchStamped, '/quad1/cmd_wrench',
                                                COMMAND_QOS)
        sent = [None]

        def command(h):
            if pilot.latest() != sent[0]:
                sent[0] = pilot.latest()
                if sent[0] == 200_000_000:
                    h.spin_until(lambda: False, 1.5)      # a later one withheld 1.5 s
                pilot.send(hover)
        h.run(timeout_s=60.0, on_spin=command)
    log = h.log_text('sim')
    assert 'no command for t=0.000 s' not in log, log
    assert 'no command for t=0.200 s after 1.0 s wall' in log, log
    assert re.search(r'final t=0\.500 s; .* late 1,', log), log

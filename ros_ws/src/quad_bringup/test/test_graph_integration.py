"""Integration: the real node executables as separate processes, each test in its own domain.

Every process is started through :mod:`quad_bringup.procs` (as ``ros2 run`` would) and stopped
in a ``finally`` block, also when an assertion fails.
"""

import re
import subprocess
import time

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor

from quad_bringup.flight import Monitor, start_graph
from quad_bringup.offline import run_scenario
from quad_bringup.procs import (Process, isolated_env, node_command, ros_args, stop_all)
from quad_bringup.scenario import scenario_files
from quad_core.msgs import fill_wrench, odometry_to_state
from quad_core.qos import COMMAND_QOS, STATE_QOS
from quad_core.trajectories import make_trajectory


def _spin_until(executor, cond, timeout_s):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not cond():
        executor.spin_once(timeout_sec=0.05)
    return cond()


def test_graph_flies_ten_seconds_in_lockstep(domain, tmp_path):
    dom, ctx = domain
    files = scenario_files('chapter2')
    mon = Monitor('/quad1', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(mon.node)
    procs = start_graph('chapter2', files, 10.0, 0.0, isolated_env(dom), str(tmp_path))
    try:
        assert mon.announce_when_matched(ex)
        _spin_until(ex, lambda: procs['clock'].poll() is not None, 120.0)
        _spin_until(ex, lambda: 10_000_000_000 in mon.cmd, 5.0)
        assert procs['clock'].poll() == 0, procs['clock'].log_text()
    finally:
        stop_all(procs.values())
        mon.node.destroy_node()
    t, p, psi, thrust = mon.arrays()
    # every control period of 10 s at 100 Hz, both directions
    assert len(mon.odom) == 1001 and len(mon.cmd) == 1001
    assert np.allclose(np.diff(t), 0.01)
    traj = make_trajectory('chapter2')
    err = np.linalg.norm(p - np.array([traj.sample(x).p for x in t]), axis=1)
    assert err[0] > 0.9 and err[100] < err[0] and err[-1] < 1e-3
    assert thrust.min() > 0.0
    log, _ = run_scenario('chapter2', 10.0, files)
    assert np.abs(log['p'] - p).max() < 1e-9     # lock-step: the graph reproduces offline
    clock_log = procs['clock'].log_text()
    assert re.search(r'real-time factor [0-9.]+, late ticks 0', clock_log), clock_log
    assert 'rejected non-finite 0' in procs['sim'].log_text()


def _start_sim_and_clock(dom, tmp_path, sim_params, rtf=1.0):
    env = isolated_env(dom)
    files = scenario_files('chapter2')
    sim = Process(node_command('quad_sim', 'sim_node', ros_args(
        namespace='/quad1', params_files=files, params=dict(lockstep=False, **sim_params))),
        env, str(tmp_path / 'sim.log'))
    clock = Process(node_command('quad_sim', 'sim_clock', ros_args(
        params_files=files, use_sim_time=False,
        params={'lockstep': False, 'real_time_factor': rtf,
                'wait_for_topics': ['/quad1/odom']})), env, str(tmp_path / 'clock.log'))
    return [sim, clock]


class _Pilot:
    """A test node: records odometry, sends commands."""

    def __init__(self, ctx):
        self.node = rclpy.create_node('pilot', context=ctx)
        self.pub = self.node.create_publisher(WrenchStamped, '/quad1/cmd_wrench', COMMAND_QOS)
        self.states = {}
        self.node.create_subscription(Odometry, '/quad1/odom', self.on_odom, STATE_QOS)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(self.node)

    def on_odom(self, msg):
        t_ns, s = odometry_to_state(msg)
        self.states[t_ns] = s

    def latest(self):
        return max(self.states) if self.states else None

    def send(self, thrust, torque=(0.0, 0.0, 0.0)):
        self.last_sent = self.latest() or 0
        self.pub.publish(fill_wrench(WrenchStamped(), self.last_sent, thrust, torque, 'b'))


def test_bad_commands_are_rejected_and_counted(domain, tmp_path):
    dom, ctx = domain
    procs = _start_sim_and_clock(dom, tmp_path, {})
    pilot = _Pilot(ctx)
    try:
        assert _spin_until(pilot.ex, lambda: len(pilot.states) > 20, 30.0)
        hover = 3.5 * 9.81
        pilot.send(float('nan'))
        pilot.send(hover, (0.0, float('inf'), 0.0))
        pilot.send(-3.0)
        t_neg = pilot.latest()
        end = t_neg + 300_000_000
        while pilot.latest() < end:
            pilot.send(hover)
            _spin_until(pilot.ex, lambda: False, 0.02)
    finally:
        stop_all(procs)
        pilot.node.destroy_node()
    log = procs[0].log_text()
    assert 'rejected non-finite command (2 so far)' in log, log
    assert 'negative thrust clamped to 0 (1 so far)' in log, log
    assert 'rejected non-finite 2, negative thrust clamped 1' in log, log
    assert all(np.all(np.isfinite(s.p)) for s in pilot.states.values())


def test_lost_commands_failsafe_then_motors_off(domain, tmp_path):
    dom, ctx = domain
    procs = _start_sim_and_clock(dom, tmp_path, {'command_timeout_s': 0.2,
                                                 'motor_cutoff_s': 0.8,
                                                 'initial_position_m': [0.0, 0.0, 5.0]},
                                 rtf=2.0)
    pilot = _Pilot(ctx)
    try:
        assert _spin_until(pilot.ex, lambda: len(pilot.states) > 5, 30.0)
        t_stop = pilot.latest() + 500_000_000
        while pilot.latest() < t_stop:
            pilot.send(3.5 * 9.81 * 1.1)            # climbing gently
            _spin_until(pilot.ex, lambda: False, 0.01)
        pilot.node.destroy_publisher(pilot.pub)
        t_stop = pilot.last_sent        # the stamp of the last command: ages count from it
        assert _spin_until(pilot.ex, lambda: pilot.latest() > t_stop + 2_000_000_000, 30.0)
    finally:
        stop_all(procs)
        pilot.node.destroy_node()
    log = procs[0].log_text()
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
def test_bad_parameter_stops_node_naming_it(domain, pkg, exe, params, key):
    dom, _ = domain
    argv = node_command(pkg, exe, ros_args(namespace='/quad1', params=params))
    r = subprocess.run(argv, env=isolated_env(dom), capture_output=True, text=True, timeout=60)
    assert r.returncode != 0
    out = r.stdout + r.stderr
    assert key in out and 'Traceback' not in out, out


def test_first_command_may_come_later_than_lockstep_wait(domain, tmp_path):
    """Start-up discovery can be slow: the first command gets ``start_wait_s`` (also while no
    command publisher is discovered yet), later ones ``lockstep_wait_s``."""
    dom, ctx = domain
    env = isolated_env(dom)
    files = scenario_files('chapter2')
    pilot = _Pilot(ctx)
    pilot.node.destroy_publisher(pilot.pub)         # the controller is not there yet
    sim = Process(node_command('quad_sim', 'sim_node', ros_args(
        namespace='/quad1', params_files=files,
        params={'lockstep': True, 'lockstep_wait_s': 1.0, 'start_wait_s': 30.0})),
        env, str(tmp_path / 'sim.log'))
    clock = Process(node_command('quad_sim', 'sim_clock', ros_args(
        params_files=files, use_sim_time=False,
        params={'lockstep': True, 'real_time_factor': 0.0, 'duration_s': 0.5,
                'odom_topics': ['/quad1/odom'], 'wait_for_topics': ['/quad1/odom']})),
        env, str(tmp_path / 'clock.log'))
    hover = 3.5 * 9.81
    try:
        assert _spin_until(pilot.ex, lambda: 0 in pilot.states, 30.0)
        _spin_until(pilot.ex, lambda: False, 2.5)        # no commander for 2.5 s
        assert pilot.latest() == 0                        # the simulator waited for it
        pilot.pub = pilot.node.create_publisher(WrenchStamped, '/quad1/cmd_wrench', COMMAND_QOS)
        sent = None
        end = time.monotonic() + 60.0
        while clock.poll() is None and time.monotonic() < end:
            if pilot.latest() != sent:
                sent = pilot.latest()
                if sent == 200_000_000:
                    _spin_until(pilot.ex, lambda: False, 1.5)   # a later one withheld 1.5 s
                pilot.send(hover)
            _spin_until(pilot.ex, lambda: False, 0.005)
    finally:
        stop_all([clock, sim])
        pilot.node.destroy_node()
    log = sim.log_text()
    assert 'no command for t=0.000 s' not in log, log
    assert 'no command for t=0.200 s after 1.0 s wall' in log, log
    assert re.search(r'final t=0\.500 s; .* late 1$', log, re.M), log

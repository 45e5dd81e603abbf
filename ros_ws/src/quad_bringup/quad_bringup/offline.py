"""Offline lock-step runner (no ROS): the same cores as the node graph, in one loop.

Order per control period ``k`` (identical to the node graph in lock-step mode):

1. the simulator's state at ``t_k`` is encoded as on the wire (Odometry round trip),
2. the controller computes the command from it,
3. the simulator holds that command while it integrates to ``t_{k+1}``.
"""

import numpy as np

from quad_core.msgs import state_to_wire, wire_to_state
from quad_core.rotations import quat_yaw


def run_lockstep(sim, controller, reference, duration_s, control_rate_hz, on_step=None):
    """Fly one vehicle in lock-step and return the logged arrays.

    :param sim: :class:`quad_sim.dynamics.QuadSimulator`.
    :param controller: a :class:`quad_control.base.Controller`.
    :param reference: object with ``sample(t)`` returning a RefSample.
    :param duration_s: simulated duration.
    :param control_rate_hz: control rate; its period must be a whole number of physics steps.
    :param on_step: optional callback ``(t, state, ref, out)`` per control step.
    :returns: dict of numpy arrays ``t, p, v, q, pd, psi, psid, thrust, torque, limited``, and
        the lists ``limits`` (names per step) and ``info`` (the cores' diagnostics per step).
    """
    period_ns = int(round(1e9 / control_rate_hz))
    if period_ns % sim.dt_ns:
        raise ValueError('control period must be a whole number of physics steps')
    n = int(round(duration_s * 1e9 / period_ns))
    log = {k: [] for k in ('t', 'p', 'v', 'q', 'pd', 'psi', 'psid', 'thrust', 'torque',
                           'limited', 'limits', 'info')}
    for k in range(n + 1):
        t_ns = k * period_ns
        sim.advance_to(t_ns)
        state = wire_to_state(*state_to_wire(sim.state))
        t = t_ns * 1e-9
        ref = reference.sample(t)
        out = controller.compute(t, state, ref)
        sim.set_command(out.thrust, out.torque, t_ns)
        log['t'].append(t)
        log['p'].append(state.p)
        log['v'].append(state.v)
        log['q'].append(state.q)
        log['pd'].append(ref.p)
        log['psi'].append(float(quat_yaw(state.q)))
        log['psid'].append(ref.psi)
        log['thrust'].append(out.thrust)
        log['torque'].append(out.torque)
        log['limited'].append(bool(out.limits))
        log['limits'].append(out.limits)
        log['info'].append(out.info)
        if on_step is not None:
            on_step(t, state, ref, out)
    return {k: (v if k in ('limits', 'info') else np.array(v)) for k, v in log.items()}


def run_scenario(name, duration_s, files=None, overrides=None):
    """Run a single-vehicle scenario offline from its parameter files.

    :param name: scenario name.
    :param duration_s: simulated duration.
    :param files: parameter files (default: :func:`quad_bringup.scenario.scenario_files`).
    :param overrides: optional ``{'quad_sim': {...}, 'quad_controller': {...}}`` applied last
        (as ``-p`` arguments would be).
    :returns: (log dict, trajectory).
    """
    from quad_core.trajectories import make_trajectory

    from .scenario import (controller_from_params, node_params, scenario_files,
                           simulator_from_params)
    files = files or scenario_files(name)
    overrides = overrides or {}
    sp = dict(node_params(files, 'quad_sim'), **overrides.get('quad_sim', {}))
    cp = dict(node_params(files, 'quad_controller'), **overrides.get('quad_controller', {}))
    traj = make_trajectory(cp.get('trajectory', 'chapter2'))
    log = run_lockstep(simulator_from_params(sp), controller_from_params(cp), traj,
                       duration_s, cp.get('control_rate_hz', 100.0))
    return log, traj


def main(argv=None):
    """Entry point of ``offline``: fly a scenario without ROS and print its summary."""
    import argparse
    import time

    from .metrics import flight_summary, format_summary
    ap = argparse.ArgumentParser(description='Offline lock-step flight (no ROS graph).')
    ap.add_argument('--scenario', default='chapter2')
    ap.add_argument('--duration', type=float, default=60.0, help='sim seconds')
    a = ap.parse_args(argv)
    wall = time.monotonic()
    log, traj = run_scenario(a.scenario, a.duration)
    wall = time.monotonic() - wall
    s = flight_summary(log['t'], log['p'], log['psi'], log['thrust'], traj)
    s['real_time_factor'] = a.duration / wall
    print(format_summary('offline %s (%.1f s sim in %.2f s wall)'
                         % (a.scenario, a.duration, wall), s))
    return 0

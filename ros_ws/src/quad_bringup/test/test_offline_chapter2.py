"""The Chapter 2 scenario offline meets its floors."""

import os

import numpy as np
import pytest

from quad_analysis import chapter2_report as ch2
from quad_analysis.metrics import flight_summary
from quad_bringup.scenario import Scenario
from quad_bringup.single import fly_offline

CONFIG = os.path.join(os.path.dirname(__file__), '..', 'config')


def _files():
    src = os.path.join(os.path.dirname(__file__), '..', '..')
    return [os.path.join(src, 'quad_sim', 'config', 'sim.yaml'),
            os.path.join(src, 'quad_control', 'config', 'lqr.yaml'),
            os.path.join(CONFIG, 'chapter2.yaml')]


@pytest.mark.slow
def test_chapter2_offline_floors():
    log, traj, _ = fly_offline(Scenario('chapter2', _files()), 60.0)
    s = flight_summary(log['t'], log['p'], log['psi'], log['thrust'], traj)
    assert s['max_error_after_20s_m'] < 1e-3
    assert s['thrust_min_n'] > 0.0
    assert abs(s['final_yaw_error_rad']) < 1e-3
    assert s['error_at_60s_m'] < s['error_at_20s_m'] < 1e-3
    assert not np.any(log['limited'])


def test_chapter2_figures_are_drawn(tmp_path):
    log, traj, _ = fly_offline(Scenario('chapter2', _files()), 3.0)
    a = ch2.arrays(log['t'], log['p'], log['psi'], log['thrust'], log['torque'], traj)
    # what the figures draw against the thesis's reference written out here (SPEC, Chapter 2):
    # a wrong reference, sign or yaw wrap in the figures' arrays fails
    t = log['t']
    pd = np.stack([10 * (1 - np.cos(np.pi * t / 360)), 10 * np.sin(np.pi * t / 180),
                   10 - 9 * np.exp(-0.2 * t)], axis=1)
    assert np.abs(a['e_p'] - (log['p'] - pd)).max() < 1e-12
    e_psi = np.angle(np.exp(1j * (log['psi'] - np.pi / 2 * np.sin(0.1 * t))))
    assert np.abs(a['e_psi'] - e_psi).max() < 1e-12
    assert np.abs(a['e_p'][0]).max() > 0.5          # it starts at rest, away from pd(0)
    names = ch2.plot(a, a, str(tmp_path))
    assert names == ['fig2_2_position_error.png', 'fig2_3_thrust.png', 'fig2_4_yaw_error.png',
                     'fig2_5_torque.png']
    assert all((tmp_path / n).stat().st_size > 10000 for n in names)

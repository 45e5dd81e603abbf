"""A scenario flown on MuJoCo is overlaid on the native model in its report (offline, no ROS)."""

import numpy as np

from quad_bringup.scenario import Scenario
from quad_bringup.single import fly_offline, native_overlay


def test_the_chapter2_flight_on_mujoco_is_the_native_one_and_its_overlay_is_drawn(tmp_path):
    """Chapter 2's vehicle is physical: MuJoCo flies the native model's flight to 1e-9 m."""
    scenario = Scenario('chapter2', sim={'physics': 'mujoco'})
    log, traj, _ = fly_offline(scenario, 2.0)
    pd = np.array([traj.sample(x).p for x in log['t']])
    over = native_overlay(scenario, 2.0, log['t'], log['p'], pd, str(tmp_path))
    assert over['max_mujoco_vs_native_m'] < 1e-9
    assert (tmp_path / over['figure']).stat().st_size > 5000
    # (a different flight is seen: the native one against a shifted copy)
    moved = native_overlay(scenario, 2.0, log['t'], log['p'] + 0.01, pd, str(tmp_path))
    assert abs(moved['max_mujoco_vs_native_m'] - np.sqrt(3) * 0.01) < 1e-9

"""The flight's video: frames rendered offscreen by MuJoCo, not blank, vehicles moving."""

import os

import numpy as np
import pytest

from quad_analysis.formation_report import planned_ground_level
from quad_analysis.video import HEIGHT, WIDTH, VideoUnavailable, frames, render_video
from quad_offline.lockstep import run_formation
from quad_sim.params import simulator_from_params
from quad_topology.formation_config import load_formation

CONFIG = os.path.join(os.path.dirname(__file__), '..', '..', 'quad_topology', 'config',
                      'formation.yaml')


@pytest.fixture(scope='module')
def flight():
    """Fly 2 s of the formation offline (the vehicles converge: they move in every picture)."""
    cfg = load_formation(CONFIG)
    return cfg, run_formation(cfg, 2.0)


def test_a_short_flight_renders_frames_that_show_the_vehicles_moving(flight, tmp_path):
    """
    Frames are not blank, the vehicles move between them, and the MP4 holds every frame.

    Slow: 21 frames rendered twice in software OpenGL (EGL here; skipped, saying why, where
    no offscreen GL exists).
    """
    cfg, log = flight
    ground = planned_ground_level(cfg, 2.0)
    # (MuJoCo imported first for the physics, with no GL backend named: as in a flight on
    # MuJoCo with --video, or an earlier test in this process)
    simulator_from_params({'physics': 'mujoco'})
    try:
        shots = list(frames(log, cfg.graphs, ground))
    except VideoUnavailable as exc:
        pytest.skip(str(exc))
    assert len(shots) == 21 and shots[0].shape == (HEIGHT, WIDTH, 3)
    for f in shots:
        assert f.std() > 5.0                # not one colour: the ground, the vehicles, edges
    # the vehicles move: consecutive frames differ, beyond the time stamp's corner
    moved = [np.abs(a[40:].astype(int) - b[40:]).mean() for a, b in zip(shots, shots[1:])]
    assert min(moved) > 0.05, moved
    path = tmp_path / 'flight.mp4'
    assert render_video(log, cfg.graphs, ground, str(path)) == 21
    assert path.stat().st_size > 10_000
    import imageio_ffmpeg
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    assert tuple(meta['size']) == (WIDTH, HEIGHT)
    assert sum(1 for _ in reader) == 21

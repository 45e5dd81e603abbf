"""Style: flake8 at 99 columns over the whole workspace; algorithm cores import no rclpy."""

import ast
import pathlib
import subprocess
import sys

SRC = pathlib.Path(__file__).resolve().parents[2]
PURE = ['quad_core/quad_core/rotations.py', 'quad_core/quad_core/jets.py',
        'quad_core/quad_core/trajectories.py', 'quad_core/quad_core/state.py',
        'quad_core/quad_core/msgs.py', 'quad_sim/quad_sim/dynamics.py',
        'quad_control/quad_control/base.py', 'quad_control/quad_control/lqr.py',
        'quad_bringup/quad_bringup/offline.py', 'quad_bringup/quad_bringup/metrics.py',
        'quad_estimator/quad_estimator/smc.py', 'quad_topology/quad_topology/graphs.py',
        'quad_bringup/quad_bringup/estimation_offline.py']


def test_flake8():
    r = subprocess.run([sys.executable, '-m', 'flake8', '--max-line-length=99',
                        '--exclude=build,install,log', str(SRC)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_cores_import_no_rclpy():
    for rel in PURE:
        tree = ast.parse((SRC / rel).read_text())
        names = [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
        names += [n.module or '' for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
        assert not any(m.split('.')[0] == 'rclpy' for m in names), rel

"""The kill-stress benchmark's rows and report parsing (quad_bench.kill_stress)."""

from quad_bench.kill_stress import _reports, transport_env
from quad_bringup.procs import PROFILES_ENV


def test_the_rows_differ_in_the_transport_alone(tmp_path):
    udp = transport_env('udp', 140, str(tmp_path))
    shm = transport_env('shm', 140, str(tmp_path))
    assert udp['ROS_DOMAIN_ID'] == shm['ROS_DOMAIN_ID'] == '140'
    text = open(udp[PROFILES_ENV]).read()
    assert 'quad_udp_localhost' in text and 'SHM' not in text          # the graph's profile
    assert udp['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SYSTEM_DEFAULT'
    assert PROFILES_ENV not in shm and shm['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'


def test_a_peer_that_never_says_done_is_hung():
    rows, done = _reports('report 0.0100 0.0020\nreport 3.5000 0.1000\ndone\n')
    assert rows == [(0.01, 0.002), (3.5, 0.1)] and done
    rows, done = _reports('report 0.0100 0.0020\n[WARN] something\n')
    assert rows == [(0.01, 0.002)] and not done

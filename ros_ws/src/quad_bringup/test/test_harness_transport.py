"""
The harness's own participant talks UDP on 127.0.0.1 only, never shared memory.

(quad_bringup.procs.HARNESS_PROFILE says why: the harness's teardown hung in 3 of about 35
suites after a graph process was killed, most likely on a shared-memory port that the killed
process left locked.) Each check runs in a fresh process: Fast DDS takes its default profile
once per process, at the first participant.
"""

import subprocess
import sys

import pytest

from quad_bringup.hosts import HostPlan
from quad_bringup.procs import GRAPH_PROFILE, PROFILES_ENV, isolated_env

pytestmark = pytest.mark.integration

PROBE = """
import rclpy
from quad_bringup.domains import domain_context
context = domain_context(%d, %r)
node = rclpy.create_node('harness_probe', context=context)
maps = open('/proc/self/maps').read()
print('shm' if '/dev/shm/fastrtps' in maps else 'no-shm')
node.destroy_node()
rclpy.try_shutdown(context=context)
"""


def _probe(domain_id, env, discovery=None):
    r = subprocess.run([sys.executable, '-c', PROBE % (domain_id, discovery)], env=env,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    return r.stdout.split()[-1]


def test_the_harness_participant_maps_no_shared_memory(domain_id, tmp_path):
    env = isolated_env(domain_id, profile_dir=str(tmp_path))
    # a flight tool started by a test or another harness: the graph's profile in its
    # environment (the terminals and fault tests start them so)
    assert _probe(domain_id, env) == 'no-shm'
    env.pop(PROFILES_ENV)                       # as the flight's own process has it from a shell
    assert _probe(domain_id, env) == 'no-shm'


def test_a_hosts_harness_of_a_localhost_plan_maps_no_shared_memory(domain_id, tmp_path):
    # (one host of a plan on this machine: the flight tool starts itself again with the plan's
    # profile, quad_bringup.formation_flight._exec_with_discovery; a terminals test's host
    # harness hung in its teardown with it, in Publisher.destroy)
    plan = HostPlan({'ground': ['clock'], 'a': ['sim1']}, discovery='localhost')
    env = isolated_env(domain_id, profile_dir=str(tmp_path),
                       participant_xml=plan.participant_xml())
    env.update(plan.ros_env())
    assert _probe(domain_id, env, plan.ros_env()) == 'no-shm'


def test_a_profile_of_the_callers_own_is_kept_and_maps_it(domain_id, tmp_path):
    # (the check above can fail: the graph's profile under a name of the user's, shared
    # memory on as rmw_fastrtps's LOCALHOST set-up has it)
    env = isolated_env(domain_id, profile_dir=str(tmp_path))
    mine = tmp_path / 'my_profile.xml'
    mine.write_text(GRAPH_PROFILE)
    env[PROFILES_ENV] = str(mine)
    assert _probe(domain_id, env) == 'shm'

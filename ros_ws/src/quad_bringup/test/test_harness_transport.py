"""
A graph's processes and the harness talk UDP on 127.0.0.1 only, never shared memory.

(quad_bringup.procs.UDP_LOCALHOST_DESCRIPTORS says why: a process killed while it holds a
shared-memory port's mutex leaves every later send to that port blocked, for seconds or for
good.) Each check runs in a fresh process: Fast DDS takes its default profile once per
process, at the first participant.
"""

import subprocess
import sys

import pytest

from quad_bringup.hosts import HostPlan
from quad_bringup.procs import PROFILES_ENV, WRITER_PROFILE, isolated_env

pytestmark = pytest.mark.integration

#: a profile of the writers alone: Fast DDS's built-in transports (shared memory and UDP)
WRITER_ONLY = ('<?xml version="1.0" encoding="UTF-8" ?>\n<profiles xmlns="http://www.eprosima.'
               'com/XMLSchemas/fastRTPS_Profiles">\n' + WRITER_PROFILE + '</profiles>\n')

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
    # (the check above can fail: a profile of the user's with shared memory, as rmw_fastrtps's
    # LOCALHOST set-up has it)
    env = isolated_env(domain_id, profile_dir=str(tmp_path))
    mine = tmp_path / 'my_profile.xml'
    mine.write_text(WRITER_ONLY)
    env[PROFILES_ENV] = str(mine)
    assert _probe(domain_id, env) == 'shm'


NODE = """
import rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node('graph_probe')
node.create_publisher(String, 'probe', 10)
maps = open('/proc/self/maps').read()
print('shm' if '/dev/shm/fastrtps' in maps else 'no-shm')
node.destroy_node()
rclpy.try_shutdown()
"""


def test_a_graph_process_maps_no_shared_memory(domain_id, tmp_path):
    # (a node process of a graph on this host, and of a localhost plan's host)
    env = isolated_env(domain_id, profile_dir=str(tmp_path))
    plan = HostPlan({'ground': ['clock'], 'a': ['sim1']}, discovery='localhost')
    planned = isolated_env(domain_id, profile_dir=str(tmp_path / 'plan'),
                           participant_xml=plan.participant_xml())
    planned.update(plan.ros_env())
    for e in (env, planned):
        r = subprocess.run([sys.executable, '-c', NODE], env=e, capture_output=True, text=True,
                           timeout=60)
        assert r.returncode == 0, r.stderr
        assert r.stdout.split()[-1] == 'no-shm'
    # (and the check can fail: rmw_fastrtps's own LOCALHOST set-up maps it)
    bare = dict(env, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    bare.pop(PROFILES_ENV)
    r = subprocess.run([sys.executable, '-c', NODE], env=bare, capture_output=True, text=True,
                       timeout=60)
    assert r.stdout.split()[-1] == 'shm', r.stderr

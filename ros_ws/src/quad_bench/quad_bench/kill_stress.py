"""
Kill-stress benchmark: ``scripts/benchmark.sh --kill-stress`` (a table, never a test).

What a process killed with SIGKILL costs the survivors, per Fast DDS transport, in one run:
``--peers`` processes publish a small message at 500 Hz to each other (reliable, keep last
10) while a victim that subscribes to all of them and publishes at 1 kHz is started and
killed with SIGKILL every 1.5-2.5 s (a seeded draw), for ``--duration`` wall seconds. Each
peer reports once a second the longest silence of any live peer (s) and its slowest
``publish`` call (s). Rows: ``shm``, rmw_fastrtps's LOCALHOST set-up (shared memory and UDP);
``udp``, this workspace's graph profile (:data:`quad_bringup.procs.GRAPH_PROFILE`, UDP on
127.0.0.1 alone). A peer that stops reporting before the end is counted as hung (it is then
killed). Each row in a ROS domain of its own, discovery kept to this machine.
"""

import argparse
import os
import random
import signal
import sys
import tempfile
import time

from quad_bringup.domains import free_domain
from quad_bringup.procs import PROFILES_ENV, Process, isolated_env

#: the peers' and the victim's publishing periods (s)
PEER_PERIOD_S, VICTIM_PERIOD_S = 0.002, 0.001
#: the victim lives this long (s), drawn uniformly, before its SIGKILL
VICTIM_LIFE_S = (1.5, 2.5)


def peer_main(index, peers, duration_s):
    """
    Run one peer: publish, listen to the others and the victim, report once a second.

    :param index: this peer's number (0..peers-1).
    :param peers: how many peers.
    :param duration_s: how long to run (wall s).
    """
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray
    rclpy.init()
    node = rclpy.create_node('peer%d' % index)
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(Float64MultiArray, 'peer%d' % index, qos)
    last, worst = {}, {'silence': 0.0, 'publish': 0.0}

    def heard(j):
        def cb(_msg):
            now = time.monotonic()
            if j in last:
                worst['silence'] = max(worst['silence'], now - last[j])
            last[j] = now
        return cb
    for j in range(peers):
        if j != index:
            node.create_subscription(Float64MultiArray, 'peer%d' % j, heard(j), qos)
    node.create_subscription(Float64MultiArray, 'victim', lambda _m: None, qos)
    msg = Float64MultiArray(data=[0.0] * 20)

    def tick():
        t = time.monotonic()
        pub.publish(msg)
        worst['publish'] = max(worst['publish'], time.monotonic() - t)
    node.create_timer(PEER_PERIOD_S, tick)
    end = time.monotonic() + duration_s
    report = time.monotonic() + 1.0
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.01)
        if time.monotonic() >= report:
            print('report %.4f %.4f' % (worst['silence'], worst['publish']), flush=True)
            worst.update(silence=0.0, publish=0.0)
            report += 1.0
    print('done', flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


def victim_main(peers):
    """
    Run the victim: subscribe to every peer, publish at 1 kHz, until killed.

    :param peers: how many peers.
    """
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray
    rclpy.init()
    node = rclpy.create_node('victim')
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(Float64MultiArray, 'victim', qos)
    for j in range(peers):
        node.create_subscription(Float64MultiArray, 'peer%d' % j, lambda _m: None, qos)
    msg = Float64MultiArray(data=[0.0] * 20)
    node.create_timer(VICTIM_PERIOD_S, lambda: pub.publish(msg))
    rclpy.spin(node)


def transport_env(transport, domain_id, work):
    """
    Return the environment of one row's processes.

    :param transport: ``shm`` or ``udp``.
    :param domain_id: ROS domain.
    :param work: folder for the profile.
    :returns: dict.
    """
    env = isolated_env(domain_id, profile_dir=work)
    if transport == 'shm':
        env.pop(PROFILES_ENV)
        env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    return env


def _reports(text):
    """Return the (silence, publish) pairs of a peer's log, and whether it said done."""
    rows = [tuple(float(x) for x in ln.split()[1:3]) for ln in text.splitlines()
            if ln.startswith('report ')]
    return rows, 'done' in text.split()


def run_row(transport, peers, duration_s, seed, work):
    """
    Run one transport's row; return its figures.

    :returns: dict ``transport``, ``kills``, ``silence_s`` (the longest of any peer),
        ``publish_s`` (the slowest publish), ``hung`` (peers that did not reach the end).
    """
    os.makedirs(work, exist_ok=True)
    env = transport_env(transport, free_domain(), work)
    me = [sys.executable, '-m', 'quad_bench.kill_stress']
    procs = [Process(me + ['--peer', str(i), '--peers', str(peers), '--duration',
                           str(duration_s)], env, os.path.join(work, 'peer%d.log' % i))
             for i in range(peers)]
    rng = random.Random(seed)
    kills = 0
    try:
        time.sleep(3.0)
        end = time.monotonic() + duration_s - 8.0
        while time.monotonic() < end:
            v = Process(me + ['--victim', '--peers', str(peers)], env,
                        os.path.join(work, 'victim.log'), append=True)
            time.sleep(rng.uniform(*VICTIM_LIFE_S))
            v.signal(signal.SIGKILL)
            v.popen.wait()
            kills += 1
        deadline = time.monotonic() + 15.0
        while time.monotonic() < deadline and any(p.poll() is None for p in procs):
            time.sleep(0.2)
    finally:
        for p in procs:
            if p.poll() is None:
                p.signal(signal.SIGKILL)
                p.popen.wait()
    rows, hung = [], 0
    for p in procs:
        r, done = _reports(p.log_text())
        rows += r
        hung += not done
    return {'transport': transport, 'kills': kills,
            'silence_s': max((r[0] for r in rows), default=float('nan')),
            'publish_s': max((r[1] for r in rows), default=float('nan')), 'hung': hung}


def main(argv=None):
    """Entry point (``benchmark --kill-stress``): run both rows, print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--kill-stress', action='store_true', help=argparse.SUPPRESS)
    ap.add_argument('--peer', type=int, help=argparse.SUPPRESS)
    ap.add_argument('--victim', action='store_true', help=argparse.SUPPRESS)
    ap.add_argument('--peers', type=int, default=4, help='publishing processes')
    ap.add_argument('--duration', type=float, default=100.0, help='wall seconds per row')
    ap.add_argument('--seed', type=int, default=1, help='seed of the victims\' lives')
    a = ap.parse_args(argv)
    if a.peer is not None:
        return peer_main(a.peer, a.peers, a.duration)
    if a.victim:
        return victim_main(a.peers)
    work = tempfile.mkdtemp(prefix='quad-kill-stress-')
    print('%-10s %6s %22s %16s %6s' % ('transport', 'kills', 'longest silence (s)',
                                       'slowest pub (s)', 'hung'))
    for transport in ('shm', 'udp'):
        r = run_row(transport, a.peers, a.duration, a.seed, os.path.join(work, transport))
        print('%-10s %6d %22.3f %16.3f %6d' % (r['transport'], r['kills'], r['silence_s'],
                                               r['publish_s'], r['hung']), flush=True)
    print('logs: %s' % work)
    return 0


if __name__ == '__main__':
    sys.exit(main())

"""
The formation over three network namespaces (``scripts/multihost.sh``), as a user runs it.

Each test runs the multihost tool as a separate process: it makes its own namespaces, veth
links and bridge (addresses only inside them), flies, and removes them. Skipped with the
reason where namespaces cannot be made (not root, no iproute2).
"""

import json
import subprocess

import pytest

from quad_bringup.procs import executable_path
from quad_netlab.multihost import can_make_namespaces
from quad_recorder.bag import read_messages

REASON = can_make_namespaces()
# (like every integration test, in the one pytest-xdist group of ros_ws/src/conftest.py: they
# run one after the other, each comparing the machine's namespaces and links before and after)
pytestmark = [pytest.mark.integration,
              pytest.mark.skipif(REASON is not None, reason=str(REASON))]


def _namespaces():
    out = subprocess.run(['ip', 'netns', 'list'], capture_output=True, text=True).stdout
    return sorted(ln.split()[0] for ln in out.splitlines() if ln.strip())


def _links():
    out = subprocess.run(['ip', '-o', 'link'], capture_output=True, text=True).stdout
    return sorted(ln.split(':')[1].strip() for ln in out.splitlines())


def _multihost(tmp_path, *args):
    before = (_namespaces(), _links())
    r = subprocess.run([executable_path('quad_netlab', 'multihost'), '--rtf', '0',
                        '--run-dir', str(tmp_path / 'run')] + list(args),
                       capture_output=True, text=True, timeout=400)
    # whatever happened, nothing it made is left
    assert (_namespaces(), _links()) == before
    assert 'namespaces and links removed\n' in r.stdout, r.stdout[-2000:]
    metrics = json.loads((tmp_path / 'run' / 'metrics.json').read_text())
    return r, metrics


@pytest.mark.parametrize('discovery,netem', [('server', None), ('multicast', 'delay 5ms loss 1%')])
def test_three_hosts_fly_the_offline_run_exactly(tmp_path, discovery, netem):
    """
    Three hosts fly the offline run exactly, also over a link that delays and loses frames.

    Through a discovery server; by multicast with host b's link delayed and lossy (reliable
    QoS repairs every loss).

    Slow: three network namespaces, a 10.5 s flight of 19 processes across them, the report.
    """
    # (10.5 s: the floors need part of the [10, 20] s window of the formation RMS)
    extra = ['--netem', netem] if netem else []
    r, m = _multihost(tmp_path, '--discovery', discovery, '--duration', '10.5', *extra)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]
    assert m['discovery'] == discovery and m['passed'] and m['faults'] == []
    # (what broke the lock-step, if anything did: the nodes' warnings and the run's output)
    why = (m['diagnostics'], r.stdout[-3000:])
    assert m['max_graph_vs_offline_position_m'] == 0.0, why
    assert m['max_graph_vs_offline_estimate_m'] == 0.0, why
    assert m['graph']['t_end_s'] == pytest.approx(10.5)
    assert m['hosts']['sim3'] == 'b' and m['hosts']['controller1'] == 'a'
    assert m['hosts']['clock'] == 'ground'
    assert 'hosts (%s discovery): sim1@a' % discovery in r.stdout
    if discovery == 'server':
        assert 'discovery server: ' in r.stdout
    for h in ('a', 'b'):
        assert '[%s] host %s: the flight ended (clock at t=10.50 s)' % (h, h) in r.stdout
    if netem:
        assert 'impairment on host b: %s' % netem in r.stdout
    if netem and 'userspace link' in r.stdout:
        # frames were really lost (the link counts them)
        dropped = [int(ln.split(', ')[1].split()[0]) for ln in r.stdout.splitlines()
                   if 'frames forwarded' in ln]
        assert len(dropped) == 2 and min(dropped) > 0, r.stdout[-2000:]


def test_a_host_cut_off_for_2_s_is_marked_the_others_fly_on_and_it_rejoins(tmp_path):
    """Slow: a 12 s flight in real time (the partition is in wall seconds)."""
    r, m = _multihost(tmp_path, '--partition-b', '4:2', '--duration', '12', '--rtf', '1')
    assert r.returncode == 3, r.stdout[-4000:] + r.stderr[-2000:]
    b = {s for s, h in m['hosts'].items() if h == 'b'}
    left = {f['node'] for f in m['faults'] if f['what'].startswith('left the graph (host b')}
    back = {f['node'] for f in m['faults'] if f['what'].startswith('back in the graph')}
    assert left == b and back == b, m['faults']
    # agents 1 and 2 (hosts ground and a) flew on as if nothing happened
    rms = m['graph']['formation_error_rms_10_20s_m']
    assert rms[0] <= 0.03 and rms[1] <= 0.03, rms
    # b's simulators paused over the gap instead of flying it: the ticks the clock sent while
    # b was out of the graph (from the harness's 'left' to its 'back', sim time) never reached
    # them, and each paused over at least that much (the clock's progress during the cut
    # depends on the machine: it waits for b until b's lease runs out). Their cumulative
    # paused_s counter (the first report after the gap may go out before the ground has
    # found host b again, and the topic is volatile; a later one carries it)
    out_s = {f['node']: f['t_s'] for f in m['faults'] if f['what'].startswith('left the graph')}
    in_s = {f['node']: f['t_s'] for f in m['faults'] if f['what'].startswith('back in the graph')}
    paused = {}
    for _, _, msg in read_messages(str(tmp_path / 'run' / 'bag'), ['/diagnostics']):
        for st in msg.status:
            for kv in st.values:
                if kv.key == 'paused_s' and st.name.endswith('sim_node'):
                    paused[st.name] = float(kv.value)
    # The gap ends when b's link is back, for every node of b at once: the first of b's nodes
    # the harness finds again marks it (it finds each node's participant again at that
    # participant's next announcement: one was found 1.3 s after the others, having paused
    # as long as they had)
    gap = min(in_s[n] for n in b) - max(out_s.values())
    for i in (3, 4, 5):
        # (the harness looks for b every 0.25 s of wall time, so its 'back' may come that
        # much after the clock reached b again)
        assert paused.get('/quad%d/sim_node' % i, 0.0) >= max(gap - 0.3, 0.01), (
            'sim%d' % i, paused, out_s, in_s)

"""
Integration: the fault policy, with real processes killed and stopped mid-flight.

Each test flies the default formation (lock-step, clock at full speed) in its own ROS domain,
kills or stops one node process at 2 s of sim time and checks that the harness records the
fault within 0.5 s of wall time, that nobody waits for the dead node from then on (the clock
logs no late tick, no simulator waits for a command), that the survivors fly on to the end,
and what each death means for its agent (README, "Failure behaviour").
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import rclpy
from rosgraph_msgs.msg import Clock as ClockMsg

from quad_analysis.formation_report import ground_hits, ground_level, read_bag, reconvergence
from quad_bringup.graph import formation_graph
from quad_bringup.domains import DOMAIN_CHECK_ENV, domain_context, free_domain, graph_users
from quad_bringup.harness import Harness
from quad_bringup.observers import FormationObserver
from quad_bringup.procs import executable_path, isolated_env
from quad_core import names
from quad_core.msgs import reference_from_msg, stamp_to_ns
from quad_core.health import transitions
from quad_core.qos import CLOCK_QOS
from quad_estimator.smc import network_bound
from quad_recorder.bag import read_messages, repair_bag
from quad_topology.graphs import cut_off_intervals, depth

pytestmark = pytest.mark.integration

DURATION_S = 6.0
FAULT_AT_NS = 2_000_000_000
RESUME_AT_S = 3.5        # a stopped node's SIGCONT: sim time, after the graph flew on without it
#: the shared flight of two deaths: vehicle 2's motors stop 3 s after its last command and it
#: falls about 1 m to the ground; the harness sends the kill when it sees 2 s on /clock, and on
#: a loaded machine the graph may be half a second further by then (6 s missed the ground once)
TWO_DEATHS_S = 7.5


def _fly(tmp_path, domain_id, victim, sig=signal.SIGKILL, resume_at_s=None,
         duration_s=DURATION_S):
    """
    Fly with ``victim`` signalled at 2 s; return (harness, run, wall times of the signals).

    :param victim: a node name, or a tuple of names all signalled at once.
    :param resume_at_s: sim time (s) at which the victims get SIGCONT, None for never. Sim time,
        not wall time: the graph gets there only after it has given up waiting for the stopped
        node and flown on without it, however fast the machine (a SIGCONT 4 s of wall time
        after the stop came after the end of the flight on a fast machine, 2026-12-24).
    """
    victims = (victim,) if isinstance(victim, str) else tuple(victim)
    graph = formation_graph(None, duration_s, 0.0, bag_dir=str(tmp_path / 'bag'))
    cfg = graph.config['cfg']
    obs = FormationObserver(cfg.n, cfg.offsets)
    sent = []

    def inject(h):
        now = time.monotonic()
        if not sent and (obs.t_ns or 0) >= FAULT_AT_NS:
            for v in victims:
                h.signal(v, sig)
            sent.append(now - h._run_start)
        elif (resume_at_s is not None and len(sent) == 1
              and (obs.t_ns or 0) >= resume_at_s * 1e9):
            for v in victims:
                h.signal(v, signal.SIGCONT)
            sent.append(now - h._run_start)
    with Harness(graph, str(tmp_path), domain_id, obs, progress=False, check_domain=False) as h:
        assert h.ready
        run = h.run(timeout_s=120.0, on_spin=inject)
    assert sent, 'the fault was never injected'
    return h, run, sent, cfg


@pytest.fixture(scope='module')
def two_deaths(tmp_path_factory, module_domain_id):
    """
    One flight for the two deaths that do not touch each other's checks.

    Estimator 3 and controller 2 killed at the same instant (agent 2 keeps its estimator,
    agent 3 its controller).

    :returns: (harness, run, sent, cfg, bag dir).
    """
    tmp = tmp_path_factory.mktemp('two_deaths')
    h, run, sent, cfg = _fly(tmp, module_domain_id, ('estimator3', 'controller2'),
                             duration_s=TWO_DEATHS_S)
    return h, run, sent, cfg, str(tmp / 'bag')


def _fault(run, node):
    (f,) = [f for f in run.faults if f['node'] == node]
    return f


def _late_ticks(h):
    return int(h.log_text('clock').rsplit('late ticks', 1)[1].split()[0])


def _waited_for(h, topic):
    """Return the clock's late ticks that waited for ``topic`` (its warnings name them)."""
    return [ln for ln in h.log_text('clock').splitlines()
            if 'not acknowledged by' in ln and topic in ln.split('not acknowledged by', 1)[1]]


def test_estimator_death_is_detected_and_the_others_fly_on(two_deaths):
    """Slow: a 6 s formation flight of 19 processes (shared with the controller's death)."""
    h, run, sent, cfg, bag = two_deaths
    assert run.clock_status == 0
    assert sorted(f['node'] for f in run.faults) == ['controller2', 'estimator3']
    f = _fault(run, 'estimator3')
    assert f['what'] == 'killed by SIGKILL'
    assert f['nodes'] == ['/quad3/estimator_node']
    assert 0.0 <= f['wall_s'] - sent[0] <= 0.5
    # nobody waited for it: no tick waited for its agent's odometry (a machine loaded by other
    # work may still make the recorder miss one wait: that is not this death's), no simulator
    # without its command
    assert _waited_for(h, '/quad3/odom') == [], h.log_text('clock')[-3000:]
    for i in range(1, 6):
        assert 'no command for' not in h.log_text('sim%d' % i)
    # controller 3 holds its last reference and hovers there
    assert 'reference gone' in h.log_text('controller3')
    # the progress line compares the survivors up to the end, agent 3 left out
    t_last, e_est, _ = h.observer.errors()
    assert t_last >= 5_000_000_000 and e_est is not None
    assert '(agent 3 left out)' in h.observer.progress(6.0, None)
    log = read_bag(bag, cfg.n, partial=True)
    assert log['t'][-1] == pytest.approx(TWO_DEATHS_S)
    t = log['t']
    assert np.isnan(log['est_p'][t > 2.5, 2]).all() and log['flown'].all()
    late = t >= 4.0
    p3 = log['p'][t >= 5.0, 2]      # it stops where its last reference was, then hovers
    assert np.ptp(p3, axis=0).max() < 0.05, 'agent 3 should hover in place'
    # the agents that keep a path from the leader still estimate it; those cut off (their
    # only in-neighbour was 3 in some graph) are the ones the report lists
    lost = cut_off_intervals(cfg.graphs, cfg.period_s, {3: f['t_s']}, TWO_DEATHS_S)
    est_err = np.linalg.norm(log['est_p'] - log['p0'][:, None, :], axis=2)
    kept = [i - 1 for i in (1, 2, 4, 5) if i not in lost]
    assert kept and est_err[late][:, kept].max() < 0.1, lost


def test_controller_death_leaves_its_vehicle_to_the_failsafe(two_deaths):
    """Slow: a 6 s formation flight of 19 processes (shared with estimator 3's death)."""
    h, run, sent, cfg, bag = two_deaths
    f = _fault(run, 'controller2')
    assert 0.0 <= f['wall_s'] - sent[0] <= 0.5
    assert _waited_for(h, '/quad2/odom') == [], h.log_text('clock')[-3000:]
    text = h.log_text('sim2')
    assert 'input mode: failsafe_hold' in text and 'no command for' not in text
    assert 'final t=%.3f s' % TWO_DEATHS_S in text       # vehicle 2 flew on to the end
    assert 'clock done: sim %.3f s' % TWO_DEATHS_S in h.log_text('clock')
    # its simulator says so on /diagnostics (failsafe), and the report gives when the vehicle
    # reached the ground
    log = read_bag(bag, cfg.n, partial=True)
    seen = transitions(log['diagnostics'])
    sim2 = [d for d in seen if d['node'] == '/quad2/sim_node']
    assert sim2 and sim2[0]['level'] == 'WARN' and 'failsafe' in sim2[0]['what'], seen
    assert 2.0 < sim2[0]['t_s'] <= 4.0
    # nothing of vehicle 1's, but for what the machine's load alone can cause: at a switch its
    # estimator holds its sample until its writer has paired with every listed reader, and
    # gives up after receiver_wait_s (an unconfirmed receiver, WARN, then OK again; seen once,
    # at t = 2 s, in a fresh clone's suite on 2026-12-18, where estimator 1 sends to neither
    # dead node)
    assert not [d for d in seen if d['node'].startswith('/quad1/') and not (
        d['node'] == '/quad1/estimator_node' and (
            d['level'] == 'OK' or d['what'] == 'since the last report: unconfirmed_receivers +1'
        ))], seen
    floor = ground_level(log, cfg.offsets)
    assert -2.1 < floor < -1.9          # the path goes down to z = -1 m
    (hit,) = ground_hits(log, {2: f['t_s']}, floor).values()
    assert hit['ground_hit_s'] is not None and f['t_s'] < hit['ground_hit_s'] <= TWO_DEATHS_S, hit


def test_clock_death_ends_the_run_and_stops_everything(domain_id, tmp_path):
    """Slow: a formation flight of 19 processes until the clock dies."""
    t0 = time.monotonic()
    h, run, sent, cfg = _fly(tmp_path, domain_id, 'clock')
    assert run.clock_status == -signal.SIGKILL
    assert [f['node'] for f in run.faults] == ['clock']
    assert 'the run ends' in run.faults[0]['what']
    # the run ended at once, and the harness stopped every other process
    assert run.wall_s < sent[0] + 2.0
    assert all(p.poll() is not None for p in h.procs.values())
    assert time.monotonic() - t0 < 60.0
    log = read_bag(str(tmp_path / 'bag'), cfg.n)
    assert 1.5 < log['t'][-1] < DURATION_S


def test_hung_estimator_is_waited_for_once_then_silent_until_it_continues(domain_id, tmp_path):
    """
    A stopped estimator is waited for once, then silent until it is continued.

    Slow: a 6 s formation flight with a SIGSTOP from 2 s to 3.5 s of sim time, and the
    lock-step wait for the hung node.
    """
    h, run, sent, cfg = _fly(tmp_path, domain_id, 'estimator4', signal.SIGSTOP,
                             resume_at_s=RESUME_AT_S)
    assert len(sent) == 2
    whats = [(f['node'], f['what']) for f in run.faults]
    assert whats == [('estimator4', 'stopped (SIGSTOP): hung'),
                     ('estimator4', 'continued (SIGCONT)')], whats
    assert run.clock_status == 0
    logs = ''.join(h.log_text('estimator%d' % i) for i in range(1, 6) if i != 4)
    # the nodes that wait for it gave up once; which of the graph's equal waits runs out first
    # is a race (seen both ways): its out-neighbours ('silent after', and 'delivers again'
    # when it is back), or the clock on the recorder's acknowledgement, which waits for every
    # estimate (the estimators run up to the clock's window ahead, so theirs start later)
    by_neighbours = 'silent after' in logs and 'delivers again' in logs
    assert by_neighbours or _waited_for(h, '/recorder/ack'), h.log_text('clock')[-3000:]
    # waited for at most lockstep_wait_s once per waiting node, not once per period
    assert _late_ticks(h) <= 3, h.log_text('clock')[-3000:]
    log = read_bag(str(tmp_path / 'bag'), cfg.n, partial=True)
    assert log['t'][-1] == pytest.approx(DURATION_S) and log['flown'].all()
    # estimator 4 came back and published again up to the end
    assert not np.isnan(log['est_p'][-1, 3]).any()


def test_a_hung_simulator_holds_the_recorder_once_then_the_recorder_paces_the_clock_again(
        domain_id, tmp_path):
    """
    A hung simulator's odometry holds /recorder/ack once; the others are acknowledged again.

    The clock gives up on the recorder's acknowledgement once (the recorder waits for the hung
    odometry), the recorder acknowledges the other agents' odometry once it lags by more than
    ``ack_lag_s``, the clock waits for the recorder again from then on (so the graph does not
    outrun it and the bag misses nothing of the others), and the odometry counts again once
    the simulator is back.

    Slow: a 6 s formation flight with a SIGSTOP from 2 s to 3.5 s of sim time (the clock's wait
    of 2 s for the hung node, then up to 2 s more for its own odometry subscriptions, which it
    makes then).
    """
    h, run, sent, cfg = _fly(tmp_path, domain_id, 'sim4', signal.SIGSTOP, resume_at_s=RESUME_AT_S)
    assert [(f['node'], f['what']) for f in run.faults] == [
        ('sim4', 'stopped (SIGSTOP): hung'), ('sim4', 'continued (SIGCONT)')]
    assert run.clock_status == 0
    clock, recorder = h.log_text('clock'), h.log_text('recorder')
    gave_up = clock.index('/recorder/ack missed a tick')
    assert '/recorder/ack delivers again' in clock[gave_up:], clock[-3000:]
    left_out = recorder.index("acknowledging without ['/quad4/odom']")
    assert 'every ack topic acknowledged again' in recorder[left_out:], recorder[-3000:]
    assert _late_ticks(h) <= 3, clock[-3000:]
    log = read_bag(str(tmp_path / 'bag'), cfg.n, partial=True)
    assert log['t'][-1] == pytest.approx(DURATION_S)
    assert np.allclose(np.diff(log['t']), 0.01)        # no instant lost
    others = [i for i in range(cfg.n) if i != 3]
    assert log['flown'][:, others].all()                # the others' odometry at every one
    assert log['flown'][-1, 3]                           # and the simulator's again at the end


def _pids_of(domain_id, exe=None, ns=None):
    """
    Return the pids of this workspace's processes in our ROS domain.

    :param exe: only those of this executable (the last path part of an argument: another
        node's parameters can name ``/quad5/sim_node``).
    :param ns: only those started in this namespace (``__ns:=``).
    """
    out = []
    for pid in os.listdir('/proc'):
        if not pid.isdigit():
            continue
        try:
            with open('/proc/%s/cmdline' % pid, 'rb') as f:
                args = f.read().decode(errors='replace').split('\0')
            with open('/proc/%s/environ' % pid, 'rb') as f:
                env = f.read().decode(errors='replace').split('\0')
        except OSError:
            continue
        cmd = ' '.join(args)
        if ('ROS_DOMAIN_ID=%d' % domain_id in env and 'python' in cmd and 'quad_' in cmd
                and (exe is None or exe in {a.rsplit('/', 1)[-1] for a in args})
                and (ns is None or '__ns:=' + ns in args)):
            out.append(int(pid))
    return out


def _fly_cli(domain_id, run_dir, duration_s, at_2s, on_line=None):
    """
    Run ``formation_flight`` as a user would; call ``at_2s(proc)`` once at 2 s of sim time.

    :returns: (exit status, output).
    """
    proc = subprocess.Popen([executable_path('quad_bringup', 'formation_flight'),
                             '--duration', str(duration_s), '--rtf', '0', '--run-dir',
                             str(run_dir), '--domain-id', str(domain_id)],
                            env=isolated_env(domain_id), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    watchdog = threading.Timer(150.0, proc.kill)
    watchdog.start()
    lines, done = [], False
    try:
        for line in proc.stdout:       # the progress lines: '  sim t=  2.00 s ...'
            lines.append(line)
            if not done and 'sim t=' in line and float(
                    line.split('sim t=')[1].split()[0]) >= 2.0:
                at_2s(proc)
                done = True
            if on_line is not None:
                on_line(line)
        proc.wait(timeout=30.0)
    finally:
        watchdog.cancel()
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert done, ''.join(lines)[-2000:]
    return proc.returncode, ''.join(lines)


def test_flight_with_a_dead_simulator_reports_it_and_exits_3(domain_id, tmp_path):
    """
    A simulator killed mid-flight is a fault: reported, and the flight exits 3.

    Slow: a formation flight through formation_flight, then its report (offline run, figures).
    """
    run_dir = tmp_path / 'run'
    killed = []

    def kill_sim5(proc):
        for pid in _pids_of(domain_id, 'sim_node', '/quad5'):
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)
    status, out = _fly_cli(domain_id, run_dir, DURATION_S, kill_sim5)
    assert killed
    assert status == 3, out[-3000:]
    assert 'fault: t=' in out and 'sim5' in out
    metrics = json.loads((run_dir / 'metrics.json').read_text())
    (f,) = [f for f in metrics['faults'] if 'source' not in f]
    assert f['node'] == 'sim5' and f['what'] == 'killed by SIGKILL'
    # controller 5 reports on /diagnostics that its odometry stopped; it is in the faults
    stale = [d for d in metrics['faults'] if d.get('source') == 'diagnostics']
    assert [d['node'] for d in stale] == ['controller5'], metrics['faults']
    assert 'odometry stale' in stale[0]['what'] and stale[0]['t_s'] > f['t_s']
    for fig in ('fig4_3_position_estimates.png', 'fig4_5_position_tracking_errors.png',
                'fault_timeline.png'):
        assert (run_dir / fig).stat().st_size > 10000


def test_existing_run_folder_is_refused_before_anything_starts(domain_id, tmp_path):
    (tmp_path / 'bag').mkdir()
    r = subprocess.run([executable_path('quad_bringup', 'formation_flight'), '--duration', '1',
                        '--run-dir', str(tmp_path), '--domain-id', str(domain_id)],
                       env=isolated_env(domain_id), capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2
    assert 'already holds a bag' in r.stderr
    assert not (tmp_path / 'logs').exists()


def test_ctrl_c_stops_every_node_reports_what_flew_and_exits_130(domain_id, tmp_path):
    """Slow: a formation flight through formation_flight, interrupted, then its report."""
    run_dir = tmp_path / 'run'
    sent, stopped = [], []

    def ctrl_c(proc):
        proc.send_signal(signal.SIGINT)          # what Ctrl-C sends it
        sent.append(time.monotonic())

    def watch(line):
        if sent and 'making the report' in line:       # printed after every node stopped
            stopped.append(time.monotonic() - sent[0])
    status, out = _fly_cli(domain_id, run_dir, 20.0, ctrl_c, watch)
    assert status == 130, out[-3000:]
    assert stopped and stopped[0] < 2.0
    assert not _pids_of(domain_id), 'node processes left running'
    metrics = json.loads((run_dir / 'metrics.json').read_text())
    assert metrics['interrupted'] is True
    # the Ctrl-C came at t >= 2 s; every node stops at once, so the last period or so that was
    # on its way to the recorder may be missing (seen: 1.93, 1.99 s)
    assert 1.9 <= metrics['graph']['t_end_s'] < 20.0
    assert (run_dir / 'fig4_3_position_estimates.png').stat().st_size > 10000
    page = (run_dir / 'report.html').read_text()
    assert page.count('<img alt=') == len(metrics['figures']) >= 6


def _sigterm_once(proc, timeout_s, cond):
    """
    Send SIGTERM to ``proc`` once ``cond()`` holds (it must still run then); wait for its end.

    :returns: (stdout, stderr, wall seconds from the signal to the end).
    """
    try:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and proc.poll() is None and not cond():
            time.sleep(0.1)
        assert proc.poll() is None, proc.communicate()
        t0 = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=60.0)
        return out, err, time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


#: a host plan whose second host never comes: the ground's harness waits for it (120 s)
NEVER_COMING_PLAN = """
discovery: localhost
start_timeout_s: 120
hosts:
  ground: [clock, leader, topology, recorder, agent 1..2]
  vehicles: [agent 3..5]
"""


def test_sigterm_during_a_start_that_cannot_complete_ends_it_within_10_s(domain_id, tmp_path):
    """
    SIGTERM while the start waits for a host that never comes: all stopped, exit 130, in 10 s.

    The harness (SHUTDOWN_S) stops every process and closes its own context within 10 s of
    the signal whatever state rclpy or DDS is in; the recorder closes its bag.

    Slow: the ground's share of a host plan (10 processes) starts, then is stopped.
    """
    plan = tmp_path / 'plan.yaml'
    plan.write_text(NEVER_COMING_PLAN)
    run_dir = tmp_path / 'run'
    proc = subprocess.Popen([executable_path('quad_bringup', 'formation_flight'), '--plan',
                             str(plan), '--host', 'ground', '--duration', '5', '--rtf', '0',
                             '--run-dir', str(run_dir), '--domain-id', str(domain_id)],
                            env=isolated_env(domain_id), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    logs = run_dir / 'logs'
    # every node of the ground's share is up (each has logged; 10 processes and the
    # harness's), the clock waits
    up = ['sim1', 'controller2', 'estimator1', 'leader', 'topology', 'recorder']
    out, err, took = _sigterm_once(proc, 90.0, lambda: all(
        (logs / (n + '.log')).is_file() and (logs / (n + '.log')).stat().st_size
        for n in up) and len(_pids_of(domain_id)) >= 11)
    assert proc.returncode == 130, (out[-2000:], err[-2000:])
    assert 'interrupted: every node stopped, no report' in err, err[-2000:]
    assert took <= 10.0, took
    assert not _pids_of(domain_id), 'node processes left running'
    # the recorder closed its bag (no flight: nothing in it, but whole)
    assert repair_bag(str(run_dir / 'bag')) == []
    assert (run_dir / 'bag' / 'metadata.yaml').is_file()
    assert 'bag closed' in (logs / 'recorder.log').read_text()


#: a harness whose one process ignores SIGINT and SIGTERM and whose observer waits for a
#: topic nobody publishes: a start that cannot complete, with a process that must be killed
STUCK_START = """
import signal, sys
from std_msgs.msg import Empty
from quad_bringup.graph import GraphSpec, NodeSpec
from quad_bringup.harness import Harness, Observer

class Deaf(NodeSpec):
    def argv(self, use_ros2=None):
        return [sys.executable, '-c', 'import signal, time; '
                'signal.signal(signal.SIGINT, signal.SIG_IGN); '
                'signal.signal(signal.SIGTERM, signal.SIG_IGN); '
                'print("deaf up", flush=True); time.sleep(600)']

class Waits(Observer):
    def attach(self, node):
        return [node.create_subscription(Empty, '/never_published', lambda m: None, 10)]

graph = GraphSpec('stuck', [Deaf('clock', 'quad_sim', 'sim_clock', role='clock')], 5.0, 0.0,
                  True, [], [])
try:
    with Harness(graph, sys.argv[1], int(sys.argv[2]), Waits(), progress=False,
                 ready_timeout_s=300.0, check_domain=False):
        pass
except KeyboardInterrupt:
    print('interrupted', flush=True)
    sys.exit(130)
"""


def test_sigterm_to_a_stuck_start_with_a_deaf_process_ends_it_within_10_s(domain_id, tmp_path):
    """
    SIGTERM while a harness waits for a start that cannot complete, one process deaf to it.

    The process ignores SIGINT and SIGTERM: the harness's stop goes on to SIGKILL without
    waiting its full per-signal timeouts (5 s each), and everything ends within SHUTDOWN_S.
    """
    proc = subprocess.Popen([sys.executable, '-c', STUCK_START, str(tmp_path), str(domain_id)],
                            env=isolated_env(domain_id), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    log = tmp_path / 'logs' / 'clock.log'
    out, err, took = _sigterm_once(proc, 60.0,
                                   lambda: log.is_file() and 'deaf up' in log.read_text())
    assert proc.returncode == 130 and 'interrupted' in out, (out, err[-2000:])
    assert took <= 10.0, took
    alive = []
    for pid in filter(str.isdigit, os.listdir('/proc')):
        try:
            with open('/proc/%s/cmdline' % pid, 'rb') as f:
                if b'deaf up' in f.read():
                    alive.append(pid)
        except OSError:
            continue
    assert not alive, 'the deaf process is left: %s' % alive


def test_a_second_graph_in_a_live_domain_is_refused(domain_id, tmp_path):
    context = domain_context(domain_id)         # a graph's clock, as another run would have it
    try:
        node = rclpy.create_node('sim_clock', context=context)
        node.create_publisher(ClockMsg, names.CLOCK, CLOCK_QOS)
        env = isolated_env(domain_id)
        env.pop(DOMAIN_CHECK_ENV)               # as a user has the check (src/conftest.py)
        r = subprocess.run([executable_path('quad_bringup', 'formation_flight'),
                            '--duration', '1', '--run-dir', str(tmp_path / 'run'),
                            '--domain-id', str(domain_id)],
                           env=env, capture_output=True, text=True, timeout=60)
        probe = rclpy.create_node('probe', context=context)
        # (the refused run's harness node is gone once its participant's leaving is
        # discovered: on a loaded machine that can take longer than the refusal itself)
        end = time.monotonic() + 10.0
        while graph_users(probe) != ['/clock publisher /sim_clock', '/sim_clock'] \
                and time.monotonic() < end:
            time.sleep(0.1)
        assert graph_users(probe) == ['/clock publisher /sim_clock', '/sim_clock']
        assert free_domain(exclude=(domain_id,)) != domain_id
    finally:
        rclpy.try_shutdown(context=context)
    assert r.returncode == 2, r.stdout + r.stderr
    assert 'ROS domain %d already has a graph running' % domain_id in r.stderr
    assert '--domain-id auto' in r.stderr and 'Traceback' not in r.stderr
    assert not (tmp_path / 'run' / 'logs').exists()


def _velocity_errors(bag, n):
    """
    Return each agent's velocity estimate less the leader's velocity, at the stamps of both.

    :returns: agent (1-based) -> (t (s), error (samples, 3) m/s).
    """
    topics = {names.agent_topic(i, names.ESTIMATE): i for i in range(1, n + 1)}
    est, lead = {i: {} for i in topics.values()}, {}
    for name, _, m in read_messages(bag, list(topics) + [names.LEADER_STATE]):
        parsed = reference_from_msg(m)
        if parsed:
            (est[topics[name]] if name in topics else lead)[parsed[0]] = parsed[1].v
    out = {}
    for i, e in est.items():
        stamps = sorted(set(e) & set(lead))
        out[i] = (np.array(stamps) * 1e-9,
                  np.array([np.asarray(e[s]) - np.asarray(lead[s]) for s in stamps]))
    return out


def _left_out(bag):
    """
    Return each estimator's left-out neighbour periods as it reported them on /diagnostics.

    :returns: list of (stamps (s), counts), ascending, one per estimator; a count is
        cumulative, so a report covers every period lost up to its stamp.
    """
    by = {}
    for _, _, m in read_messages(bag, [names.DIAGNOSTICS]):
        for st in m.status:
            values = {kv.key: kv.value for kv in st.values}
            if 'estimator' in st.name and 'left_out_periods' in values:
                by.setdefault(st.name, []).append((stamp_to_ns(m.header.stamp) * 1e-9,
                                                   int(values['left_out_periods'])))
    return [(np.array([s for s, _ in sorted(r)]), np.array([c for _, c in sorted(r)]))
            for r in by.values()]


def _lost_between(reports, t0, t):
    """
    Return the periods the estimators lost (summed) from ``t0`` to each of the times ``t``.

    At most: each estimator's count at its first report at or after ``t`` (its last one past
    its last report) less its count at its last report at or before ``t0``. (One estimator's
    periods show only in its own next report, which can come up to a second later than
    another's: the total at another estimator's report says nothing of them yet.)

    :param reports: :func:`_left_out`.
    :param t0: start of the window (s).
    :param t: times (s), array.
    :returns: array like ``t``.
    """
    out = np.zeros(len(t))
    for stamps, counts in reports:
        k0 = np.searchsorted(stamps, t0 + 1e-9) - 1
        base = counts[k0] if k0 >= 0 else 0
        k = np.minimum(np.searchsorted(stamps, np.asarray(t) - 1e-9), len(counts) - 1)
        out += counts[k] - base
    return out


def _assert_4_7_brings_it_back(bag, cfg, log, back, r):
    """
    Assert that the estimates, agent 3's respawned at ``back`` (s), came back as (4.7) allows.

    The bound is :func:`quad_estimator.smc.network_bound`'s argument, per component: the
    largest velocity error over the agents ``V`` falls at ``beta1`` less the leader's
    acceleration bound or faster until it is gone, the largest position error grows at most at
    ``V`` meanwhile and then falls at ``alpha1`` until it is within the chattering. The
    respawned estimate pulls its out-neighbours' estimates off the leader too (metres, seen),
    so the bound is the network's, not agent 3's alone. It holds for the periods in which
    every estimator heard its neighbours: a period in which one was left out (a new
    subscription that had not paired yet, 79 periods seen) counts as lost. It starts at the
    first diagnostics instant after which the bag holds agent 3's estimate (the recorder may
    miss a new writer's first samples: 1.2 s seen); the estimate must have come back when the
    flight is long enough for that bound.

    The argument is continuous-time; at 100 Hz each receiver acts on its in-neighbour's sample
    of the period before, carried forward by the rate it estimates from that neighbour's
    samples, so an estimate k hops below the largest error may trail it by up to k steps of
    alpha1 h in the direction that error last moved, and overshoot it that much when a graph
    switch turns it round (seen: agents 4 and 5, two and three hops below the respawned
    agent 3, 6 cm past it for 0.1 s after the switch at 8 s, while it closed in at exactly
    alpha1). The position bound allows alpha1 h per hop of the deepest digraph beyond ``tol``.

    :param r: agent 3's :func:`reconvergence` entry.
    """
    g, tol, tol_v = cfg.gains, 0.05, 0.15
    h, xi = 1.0 / cfg.estimator_rate_hz, cfg.bounds['accel_bound_mps2']
    alpha, fall_v = g['alpha1'], g['beta1'] - xi
    n = cfg.n
    hops = max(float(np.max(depth(np.asarray(a)))) for a in cfg.graphs)
    tol_x = tol + alpha * h * hops
    reports = _left_out(bag)
    t_diag = np.unique(np.concatenate([stamps for stamps, _ in reports]))
    t3 = log['t'][(log['t'] >= back - 1e-9) & np.isfinite(log['est_p'][:, 2, 0])][0]
    k_s = np.searchsorted(t_diag, t3 - 1e-9)
    assert k_s < len(t_diag), 'no diagnostics after %.2f s' % t3
    t_s = t_diag[k_s]
    k1 = np.searchsorted(log['t'], t_s - 1e-9)
    t = log['t'][k1:]
    ep = np.abs(log['est_p'][k1:] - log['p0'][k1:, None, :])         # (t, agent, component)
    ev, errors = [], _velocity_errors(bag, n)
    for i in range(1, n + 1):
        tv, e = errors[i]
        j = np.searchsorted(tv, t[0] - 1e-9)
        assert j < len(tv) and abs(tv[j] - t[0]) < 1e-6, (i, t[0])
        ev.append(np.abs(e[j]))
    x0, v0 = np.nanmax(ep[0], axis=0), np.max(ev, axis=0)            # per component
    # periods lost by t: all those each estimator's next report counted (they may come early)
    after = _lost_between(reports, t_s, t)
    tau = np.maximum(t - t[0] - h * after, 0.0)[:, None]
    tv1 = v0 / fall_v                                                   # rates exact by then
    grown = x0 + v0 * np.minimum(tau, tv1) - 0.5 * fall_v * np.minimum(tau, tv1) ** 2
    grown += v0 * h * after[:, None]            # (a lost period: V at most, for a period)
    x_bound = np.maximum(tol, grown - alpha * np.maximum(tau - tv1, 0.0))
    over = np.argwhere(ep > x_bound[:, None, :] + tol_x)
    assert not len(over), (r, x0, v0, [(t[k], i + 1, ep[k, i]) for k, i, _ in over[:5]])
    t_exact = t[0] + h * after[-1] + network_bound(
        ep[0][np.isfinite(ep[0][:, 0])], np.array(ev), alpha, g['beta1'], xi)
    if t_exact + 1.0 <= t[-1]:
        assert r['reconverged_s'] is not None, (r, t_exact)
    for i in range(1, n + 1):
        tv, e = errors[i]
        late = tv >= t[0] - 1e-9
        v_bound = np.maximum(v0 - fall_v * np.interp(tv[late], t, tau[:, 0])[:, None], 0.0)
        v_bound += xi * h * np.interp(tv[late], t, after)[:, None] + tol_v
        over_v = np.argwhere(np.abs(e[late]) > v_bound)
        assert not len(over_v), (i, v0, [(tv[late][k], e[late][k]) for k, _ in over_v[:5]])


def test_respawned_estimator_starts_from_its_initial_estimate_and_reconverges(domain_id,
                                                                              tmp_path):
    """
    A respawned estimator starts from its initial estimate and reconverges.

    Slow: a 12 s formation flight: the respawned estimator needs seconds to come back from
    metres off.
    """
    # (metres off when it is back: at alpha1 = 3 m/s the estimate needs seconds to return)
    graph = formation_graph(None, 12.0, 0.0, bag_dir=str(tmp_path / 'bag'))
    cfg = graph.config['cfg']
    obs = FormationObserver(cfg.n, cfg.offsets)
    sent = []

    def inject(h):
        if not sent and (obs.t_ns or 0) >= FAULT_AT_NS:
            h.signal('estimator3', signal.SIGKILL)
            sent.append(h.wall_s())
    with Harness(graph, str(tmp_path), domain_id, obs, progress=False, respawn=True,
                 check_domain=False) as h:
        assert h.ready
        run = h.run(timeout_s=150.0, on_spin=inject)
    assert sent and run.clock_status == 0
    whats = [(f['node'], f['what'].split(' (')[0]) for f in run.faults]
    assert whats == [('estimator3', 'killed by SIGKILL'), ('estimator3', 'respawned'),
                     ('estimator3', 'back')], run.faults
    back = run.faults[2]['t_s']
    # (when it is back depends on how fast the machine starts a Python process: 7.4 s seen)
    assert back < 10.0
    text = h.log_text('estimator3')
    assert text.count('estimator at 100.0 Hz') == 2       # one log, both lives
    log = read_bag(str(tmp_path / 'bag'), cfg.n, partial=True)
    (r,) = reconvergence(log, {3: back}).values()
    # it started again from its initial estimate (its second life's first estimate is exactly
    # that; the recorder may miss the first samples of a new writer on a volatile topic, and
    # how far off it still is when the harness sees it back depends on when that is, 0.004 m
    # to 9.7 m seen), then came back to the leader
    firsts = [ln for ln in text.splitlines() if 'first estimate, t=' in ln]
    assert len(firsts) == 2, firsts
    p0 = [float(v) for v in firsts[1].split('position [')[1].split(']')[0].split(',')]
    assert np.allclose(p0, cfg.est_p0[2], rtol=0, atol=1e-9), firsts[1]
    e3 = log['est_p'][:, 2]
    missing = np.isnan(e3).any(axis=1)
    gap = np.nonzero(missing & (log['t'] > FAULT_AT_NS * 1e-9))[0]
    assert len(gap), 'no gap in the estimate after the kill'
    _assert_4_7_brings_it_back(str(tmp_path / 'bag'), cfg, log, back, r)
    assert not np.isnan(log['est_p'][-1, 2]).any()

"""
The fault matrix: the default formation flown once per fault, one table of what happened.

``scripts/fault_matrix.sh [--rows a,b] [--duration S] [--out DIR] [--workers N] [--scheduler
ADDRESS] [--resume]`` is a campaign (``share/quad_bench/campaigns/fault_matrix.yaml``, run on
Dask by :func:`quad_campaign.cli.run_campaign` like any other: its table, report and cache):
one run per row of :data:`ROWS`, each flown by :func:`fly_run` as a node graph (lock-step,
clock at full speed) in a process of its own, a free ROS domain and its own run folder, the
row's fault injected at 5 s of sim time from the harness. One worker by default, so the rows
fly one after the other as they always did (the detection times are wall times). It prints:

* ``detected after``: wall seconds from the injection to the harness's fault record (a death
  or a hang), or sim seconds to the first ``/diagnostics`` report that shows it (``sim``);
* ``completed``: whether the flight reached its duration, and its exit status;
* ``agents in formation``: agents whose formation error stayed <= 5 cm over the last second,
  of all (n/a when the bag ends early: a dead clock or recorder); ``floor``: every agent the
  fault did not hit (its own nodes, or no path from the leader) has formation RMS over
  [10, 20] s <= 5 cm;
* ``rejected``: the ``rejected_*`` and ``older_than_held`` counters of every node's last
  ``/diagnostics`` report, summed;
* ``bag lost``: messages published (the publishers' own counts on ``/diagnostics``: odometry,
  commands, estimates, leader states) but not in the bag, up to the publisher's last report
  one second before the bag ends.

The matrix is written to ``<out>/fault_matrix.json`` and ``fault_matrix.md`` beside the
campaign's ``results.parquet`` and ``campaign.html``; each row's run folder is
``<out>/runs/run-<k>/<row>/``.
"""

import argparse
import copy
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import yaml

import numpy as np
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Float64MultiArray, MultiArrayDimension, String
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from quad_analysis.metrics import agents_in_formation, formation_errors
from quad_core import names
from quad_core.msgs import (ns_to_stamp, odometry_to_state, reference_from_msg, stamp_to_ns,
                            wrench_to_command)
from quad_core.qos import (CLOCK_QOS, COMMAND_QOS, ESTIMATE_QOS, LATCHED_QOS, STATE_QOS)
from quad_recorder.bag import read_messages
from quad_bringup.formation_flight import FlightOptions, exit_status, run_formation_flight
from quad_bringup.domains import closes_contexts_last, free_domain
from quad_bringup.procs import executable_path, isolated_env

FAULT_AT_NS = 5_000_000_000
#: the agent whose nodes the per-agent faults hit
AGENT = 3
#: how long a stopped estimator stays stopped (wall s)
STOP_S = 3.0


class Fault:
    """
    One row of the matrix: what is done to the flight at 5 s, and the exit status it expects.

    The injector calls :meth:`start` once, :meth:`again` after every harness spin while the
    fault lasts (``inj.until``, wall s), :meth:`end` when it is over, :meth:`finish` after the
    flight.

    :param what: the row's description.
    :param expected_exit: the flight's expected exit status.
    """

    #: :meth:`again` decides itself when the fault is over (it clears ``inj.until``)
    ends_itself = False

    def __init__(self, what, expected_exit):
        self.what, self.expected_exit = what, expected_exit

    def start(self, h, inj):
        """Inject the fault (the harness ``h`` at the injection, ``inj`` its state)."""

    def again(self, h, inj):
        """Go on with a lasting fault."""

    def end(self, h, inj):
        """End a lasting fault."""

    def finish(self, inj):
        """Wait for what the fault left running once the flight has ended."""


class Kill(Fault):
    """SIGKILL of one node's process."""

    def __init__(self, node, what):
        super().__init__('SIGKILL of %s' % what, 3)
        self.node = node

    def start(self, h, inj):
        h.signal(self.node, signal.SIGKILL)


class StopEstimator(Fault):
    """SIGSTOP of agent :data:`AGENT`'s estimator, for ``stop_s`` or to the end (None)."""

    def __init__(self, stop_s):
        super().__init__(
            'SIGSTOP of estimator%d for %.0f s, then SIGCONT' % (AGENT, stop_s) if stop_s else
            'SIGSTOP of estimator%d to the end: its estimate goes silent' % AGENT, 3)
        self.stop_s = stop_s

    def start(self, h, inj):
        h.signal('estimator%d' % AGENT, signal.SIGSTOP)
        if self.stop_s:
            inj.until = inj.wall + self.stop_s

    def end(self, h, inj):
        h.signal('estimator%d' % AGENT, signal.SIGCONT)


def _pair(h, pubs):
    """
    Spin until each new publisher has paired with every reader of its topic (or MATCH_WAIT_S).

    A fault's window begins then: messages from publishers still being discovered reach
    nobody (on 2026-12-23, with the graph flying faster, a second clock's 2 s and a second
    of garbage each went by once with nothing received and nothing rejected).

    :param h: the harness.
    :param pubs: rclpy publishers.
    """
    h.spin_until(lambda: all(p.get_subscription_count() >= max(
        1, h.node.count_subscribers(p.topic_name)) for p in pubs), MATCH_WAIT_S)


class SecondClock(Fault):
    """A second /clock publisher: ticks 100 s ahead and at 0, 20 Hz for 2 s."""

    def __init__(self):
        super().__init__('a second /clock publisher: ticks 100 s ahead and at 0, 20 Hz for 2 s',
                         0)

    def start(self, h, inj):
        inj.pubs = [h.node.create_publisher(ClockMsg, names.CLOCK, CLOCK_QOS)]
        _pair(h, inj.pubs)
        inj.until = h.wall_s() + 2.0

    def again(self, h, inj):
        # at 20 Hz, fixed stamps (the harness's own idea of the time follows /clock too)
        if h.wall_s() < inj.next_wall:
            return
        inj.next_wall = h.wall_s() + 0.05
        for stamp in (inj.t_ns + 100_000_000_000, 0):
            msg = ClockMsg()
            ns_to_stamp(stamp, msg.clock)
            inj.pubs[0].publish(msg)


class Garbage(Fault):
    """NaN, malformed and far-future messages on agent :data:`AGENT`'s inputs for 1 s."""

    def __init__(self):
        super().__init__('NaN, malformed and far-future messages on every input topic of agent '
                         '%d, the leader and the topology, at 100 Hz for 1 s' % AGENT, 0)

    def start(self, h, inj):
        inj.pubs = _garbage_publishers(h.node)
        _pair(h, [pub for pub, _ in inj.pubs])
        inj.until = h.wall_s() + 1.0

    def again(self, h, inj):
        # at the topics' own rate: published at every spin of the harness it was a flood
        # that pushed real samples out of the readers' keep-last histories
        if h.wall_s() < inj.next_wall:
            return
        inj.next_wall = h.wall_s() + GARBAGE_PERIOD_S
        t = h.observer.t_ns or inj.t_ns
        for pub, make in inj.pubs:
            pub.publish(make(t))


class SecondGraph(Fault):
    """A second formation_flight started into the same domain (it must be refused)."""

    ends_itself = True

    def __init__(self):
        super().__init__('a second formation_flight started into the same domain', 0)

    def start(self, h, inj):
        inj.proc = subprocess.Popen(
            [executable_path('quad_bringup', 'formation_flight'), '--duration', '2',
             '--rtf', '0', '--domain-id', str(inj.domain_id), '--run-dir',
             os.path.join(inj.work, 'second')], env=isolated_env(inj.domain_id),
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        inj.until = inj.wall + 60.0

    def again(self, h, inj):
        if inj.proc.poll() is None:
            if h.wall_s() < inj.until:
                return
            inj.proc.kill()
        err = inj.proc.communicate()[1]
        inj.second = (inj.proc.returncode, round(h.wall_s() - inj.wall, 2),
                      (err.strip().splitlines() or [''])[-1])
        inj.until = None

    def finish(self, inj):
        if inj.proc is not None and inj.second is None:
            try:
                err = inj.proc.communicate(timeout=60)[1]
            except subprocess.TimeoutExpired:
                inj.proc.kill()
                err = inj.proc.communicate()[1]
            inj.second = (inj.proc.returncode, None, (err.strip().splitlines() or [''])[-1])


#: longest wall wait for the garbage publishers to pair with their readers (s)
MATCH_WAIT_S = 5.0
#: wall seconds between two rounds of garbage (the formation's topics run at 100 Hz)
GARBAGE_PERIOD_S = 0.01
#: the rows, in the matrix's order: name -> :class:`Fault`
ROWS = {
    'kill clock': Kill('clock', 'sim_clock'),
    'kill sim': Kill('sim%d' % AGENT, 'sim%d' % AGENT),
    'kill controller': Kill('controller%d' % AGENT, 'controller%d' % AGENT),
    'kill estimator': Kill('estimator%d' % AGENT, 'estimator%d' % AGENT),
    'kill leader': Kill('leader', 'the leader'),
    'kill topology': Kill('topology', 'the topology manager'),
    'kill recorder': Kill('recorder', 'the recorder'),
    'stop estimator': StopEstimator(STOP_S),
    'silent estimate': StopEstimator(None),
    'second clock': SecondClock(),
    'second graph': SecondGraph(),
    'garbage': Garbage(),
}
#: the publishers whose counts the bag is checked against: (node, counter, topic)
PUBLISHED = [('/leader_node', 'samples', names.LEADER_STATE)]


class Injector:
    """
    The ``on_spin`` hook of one row: injects its fault once the flight passes 5 s.

    :param row: a key of :data:`ROWS`.
    :param domain_id: the flight's ROS domain.
    :param work: a folder for a second flight's run.
    """

    def __init__(self, row, domain_id, work):
        self.row, self.domain_id, self.work = row, domain_id, work
        self.fault = ROWS[row]
        self.wall = None            # wall s (harness) and sim ns of the injection
        self.t_ns = None
        self.until = None           # wall s at which a lasting fault ends
        self.pubs = None
        self.second = None          # (exit status, wall s, last line) of a second flight
        self.proc = None
        self.next_wall = 0.0

    def __call__(self, h):
        """Inject, continue, or stop the row's fault (called after every harness spin)."""
        t = h.observer.t_ns or 0
        if self.wall is None:
            if t >= FAULT_AT_NS:
                self.wall, self.t_ns = h.wall_s(), t
                self.fault.start(h, self)
            return
        if self.until is None:
            return
        if h.wall_s() < self.until or self.fault.ends_itself:
            self.fault.again(h, self)
        else:
            self.until = None
            self.fault.end(h, self)

    def finish(self):
        """Wait for what the fault left running (a second flight still being refused)."""
        self.fault.finish(self)


def _garbage_publishers(node):
    """Return (publisher, message maker) pairs of NaN or malformed messages per input topic."""
    nan = float('nan')

    def cmd(t):
        m = WrenchStamped()
        ns_to_stamp(t + 60_000_000_000, m.header.stamp)     # ahead: not "older than held"
        m.wrench.force.z = nan
        return m

    def odom(t):
        m = Odometry()
        ns_to_stamp(t, m.header.stamp)
        m.pose.pose.position.x = nan
        return m

    def traj(t):
        m = JointTrajectory()
        ns_to_stamp(t, m.header.stamp)
        m.joint_names = ['x', 'y', 'z', 'yaw']
        m.points = [JointTrajectoryPoint(positions=[nan] * 4, velocities=[0.0] * 4)]
        return m

    def future_traj(t):         # well-formed, but stamped by another clock
        m = traj(t + 60_000_000_000)
        m.points[0].positions = [1.0, 2.0, 3.0, 0.0]
        return m

    def empty_traj(t):
        m = JointTrajectory()
        ns_to_stamp(t, m.header.stamp)
        return m

    def bounds(_t):
        m = Float64MultiArray()
        m.layout.dim = [MultiArrayDimension(label='accel_bound_mps2', size=1, stride=1)]
        m.data = [nan, 1.0]
        return m

    def text(_t):
        return String(data='{"n": "garbage", [')

    a = names.agent_topic
    spec = [(WrenchStamped, a(AGENT, names.CMD_WRENCH), COMMAND_QOS, cmd),
            (Odometry, a(AGENT, names.ODOM), STATE_QOS, odom),
            (JointTrajectory, a(AGENT, names.ESTIMATE), ESTIMATE_QOS, traj),
            (JointTrajectory, a(AGENT, names.ESTIMATE), ESTIMATE_QOS, future_traj),
            (JointTrajectory, names.LEADER_STATE, ESTIMATE_QOS, empty_traj),
            (Float64MultiArray, names.LEADER_BOUNDS, LATCHED_QOS, bounds),
            (String, names.TOPOLOGY_GRAPHS, LATCHED_QOS, text),
            (String, names.GRAPH_GONE, LATCHED_QOS, lambda _t: String(data='garbage,\0!'))]
    return [(node.create_publisher(cls, topic, qos), make) for cls, topic, qos, make in spec]


def bag_counts(bag_dir, n):
    """
    Return what a run's bag says about its publishers.

    :param bag_dir: bag folder.
    :param n: number of agents.
    :returns: (reports, stamps, end_ns): reports node name -> list of (t_ns, values dict)
        from /diagnostics, in the order of their stamps (a bag is in the order of the
        recorder's ROS time, which a second /clock moves back and forth: the newest report
        was read before older ones); stamps topic -> sorted distinct stamps of its valid
        messages; end_ns the newest stamp in the bag.
    """
    topics = [names.LEADER_STATE, names.DIAGNOSTICS] + [
        names.agent_topic(i, k) for i in range(1, n + 1)
        for k in (names.ODOM, names.CMD_WRENCH, names.ESTIMATE)]
    reports, stamps = {}, {t: set() for t in topics if t != names.DIAGNOSTICS}
    for topic, _, m in read_messages(bag_dir, topics):
        if topic == names.DIAGNOSTICS:
            t = stamp_to_ns(m.header.stamp)
            for st in m.status:
                reports.setdefault(st.name, []).append(
                    (t, {kv.key: kv.value for kv in st.values}))
            continue
        kind = names.agent_of_topic(topic)
        if kind and kind[1] == names.CMD_WRENCH:
            t, f, tau = wrench_to_command(m)
            got = (t,) if math.isfinite(f) and np.all(np.isfinite(tau)) else None
        else:       # both return None for a non-finite or malformed message
            got = (odometry_to_state if kind and kind[1] == names.ODOM
                   else reference_from_msg)(m)
        if got is not None:
            stamps[topic].add(got[0])
    for rep in reports.values():
        rep.sort(key=lambda r: r[0])    # (stable: a node's reports of one stamp keep order)
    end = max((max(s) for s in stamps.values() if s), default=0)
    return reports, {k: sorted(v) for k, v in stamps.items()}, end


def lost_messages(reports, stamps, end_ns, n):
    """
    Return the messages a publisher counted but the bag lacks (up to one second before its end).

    :param reports: from :func:`bag_counts`.
    :param stamps: from :func:`bag_counts`.
    :param end_ns: from :func:`bag_counts`.
    :param n: number of agents.
    :returns: dict topic -> count (only topics with losses).
    """
    pubs = list(PUBLISHED)
    for i in range(1, n + 1):
        ns = names.namespace(i)
        pubs += [(ns + '/sim_node', 'odometry', names.agent_topic(i, names.ODOM)),
                 (ns + '/controller_node', 'commands', names.agent_topic(i, names.CMD_WRENCH)),
                 (ns + '/estimator_node', 'estimates', names.agent_topic(i, names.ESTIMATE))]
    out = {}
    for node, what, topic in pubs:
        rep = [v for t, v in reports.get(node, []) if t <= end_ns - 1_000_000_000]
        if not rep or (what + '_published') not in rep[-1]:
            continue
        count = int(rep[-1][what + '_published'])
        newest = int(round(float(rep[-1][what + '_newest_s']) * 1e9))
        have = sum(1 for s in stamps[topic] if s <= newest)
        if count > have:
            out[topic] = count - have
    return out


def rejected_total(reports):
    """
    Return the sum of the rejection counters in every node's last report.

    :param reports: from :func:`bag_counts`.
    :returns: int.
    """
    total = 0
    for rep in reports.values():
        last = rep[-1][1]
        total += sum(int(float(v)) for k, v in last.items()
                     if k.startswith('rejected') or k == 'older_than_held')
    return total


def fly_row(row, duration_s, out_dir, figures=False, config=None):
    """
    Fly one row and return its line of the matrix.

    :param row: a key of :data:`ROWS`.
    :param duration_s: sim seconds.
    :param out_dir: the matrix's folder (the row's run folder is made inside).
    :param figures: draw the row's report figures too (its metrics and page are always made).
    :param config: formation file (None: the installed one).
    :returns: dict.
    """
    run_dir = os.path.join(out_dir, row.replace(' ', '_'))
    domain = free_domain()
    inj = Injector(row, domain, run_dir)
    t0 = time.monotonic()
    metrics, passed = run_formation_flight(
        FlightOptions(config=config, duration_s=duration_s, rtf=0.0, run_dir=run_dir,
                      domain_id=domain, progress=False, figures=figures), on_spin=inj)
    inj.finish()
    status = exit_status(passed, metrics['faults'])
    n = len(metrics['graph']['formation_error_rms_10_20s_m'] or []) or 5
    reports, stamps, end_ns = bag_counts(os.path.join(run_dir, 'bag'), n)
    line = {'fault': row, 'what': ROWS[row].what, 'expected_exit': ROWS[row].expected_exit,
            'exit': status, 'wall_s': round(time.monotonic() - t0, 1),
            't_end_s': metrics['graph']['t_end_s'],
            'completed': metrics['completed'],
            'injected_t_s': None if inj.t_ns is None else inj.t_ns * 1e-9,
            'faults': metrics['faults'], 'diagnostics': metrics['diagnostics'],
            'rejected': rejected_total(reports),
            'graph_vs_offline_m': metrics.get('max_graph_vs_offline_position_m'),
            'bag_lost': lost_messages(reports, stamps, end_ns, n)}
    line['detected_after'] = _detected(inj, metrics, row)
    if inj.second is not None:
        line['second_flight'] = {'exit': inj.second[0], 'wall_s': inj.second[1],
                                 'said': inj.second[2]}
    line.update(_formation(run_dir, metrics, n, duration_s, row))
    return line


def _detected(inj, metrics, row):
    if inj.t_ns is None:
        return None
    if row == 'second graph':
        if inj.second is None:
            return None
        return '%s (second flight exit %d)' % (
            'after the flight' if inj.second[1] is None else '%.2f' % inj.second[1],
            inj.second[0])
    mine = [f for f in metrics['faults'] if 'source' not in f and f['wall_s'] is not None
            and f['wall_s'] >= inj.wall - 0.05]
    if mine:
        return '%.2f' % max(0.0, mine[0]['wall_s'] - inj.wall)
    # (a report stamped at the injection's own instant counts: its counters may already hold
    # the garbage of that period, seen: every WARN at t = 5.0 s, injected at t = 5.0 s)
    seen = [d['t_s'] for d in metrics['diagnostics'] if d['level'] != 'OK'
            and d['t_s'] >= inj.t_ns * 1e-9]
    return '%.2f sim' % (min(seen) - inj.t_ns * 1e-9) if seen else None


def _formation(run_dir, metrics, n, duration_s, row):
    from quad_analysis.formation_report import read_bag
    from quad_bringup.scenario import formation_config
    cfg = formation_config(os.path.join(run_dir, 'formation.yaml'))
    log = read_bag(os.path.join(run_dir, 'bag'), n, partial=True)
    # (r20: the bag's last two stamps had no leader sample, NaN errors for every agent, and
    # every agent was counted out of formation at 0.9-1.6 cm: each is judged on its samples)
    in_formation = (agents_in_formation(log['t'], formation_errors(log, cfg.offsets))
                    if log['t'][-1] >= duration_s - 0.1 else None)    # the bag ends early
    hit = set(int(a) for a in metrics.get('fault_effects', {}).get('lost_leader_path_s', {}))
    if row == 'garbage':
        hit.add(AGENT)      # its own input topics carried the garbage
    for f in metrics['faults']:
        agent = f['node'][-1] if f['node'][-1:].isdigit() else None
        if agent:
            hit.add(int(agent))
    rms = metrics['graph']['formation_error_rms_10_20s_m'] or [None] * n
    unhit = [i for i in range(1, n + 1) if i not in hit]
    ok = all(rms[i - 1] is not None and not math.isnan(rms[i - 1]) and rms[i - 1] <= 0.05
             for i in unhit) if metrics['graph']['t_end_s'] >= 20.0 else None
    return {'in_formation_at_end': in_formation, 'hit_agents': sorted(hit), 'floor': ok,
            'formation_rms_10_20s_m': rms}


#: the shipped campaign of the matrix (``share/quad_bench/campaigns``)
CAMPAIGN_FILE = 'fault_matrix.yaml'
#: what a row of the campaign keeps (:func:`quad_campaign.runners.plugin`)
CAMPAIGN_METRICS = {
    'detected_after_wall_s': 'wall s from the injection to the harness\'s fault record',
    'detected_after_sim_s': 'sim s to the first /diagnostics report that shows the fault',
    'detected': 'how the fault was seen, as the table says it',
    'exit': 'the flight\'s exit status', 'expected_exit': 'the exit status the row expects',
    'completed': 'yes: the clock reached the duration', 't_end_s': 'the bag\'s last sim s',
    'agents': 'agents in the formation',
    'in_formation_at_end': 'agents within 5 cm over the last second (none: the bag ends '
                           'early)',
    'floor': 'PASS: every agent the fault did not hit has formation RMS over [10, 20] s <= 5 '
             'cm; n/a: the bag ends before 20 s',
    'rejected': 'rejection counters of every node\'s last /diagnostics report, summed',
    'bag_lost': 'messages published but not in the bag',
    'graph_vs_offline_m': 'the largest distance from the offline run (m; none: no bag to '
                          'compare)',
    'as_expected': 'yes: the exit status expected, the flight completed (but the clock\'s '
                   'death), the floor not failed',
}
CAMPAIGN_WORDS = ('detected', 'completed', 'in_formation_at_end', 'floor', 'as_expected')


def row_metrics(line):
    """
    Return a row's campaign metrics from its line of the matrix (:func:`fly_row`).

    :param line: dict.
    :returns: dict of :data:`CAMPAIGN_METRICS`.
    """
    det = line['detected_after']
    wall = sim = None
    if det is not None and det.endswith(' sim'):
        sim = float(det.split()[0])
    elif det is not None and det[:1].isdigit():
        wall = float(det.split()[0])
    inf = line['in_formation_at_end']
    gap = line.get('graph_vs_offline_m')
    expected = (line['exit'] == line['expected_exit']
                and (line['completed'] or line['fault'] == 'kill clock')
                and line['floor'] is not False)
    return {'detected_after_wall_s': wall, 'detected_after_sim_s': sim,
            'detected': det or 'not detected', 'exit': line['exit'],
            'expected_exit': line['expected_exit'],
            'completed': 'yes' if line['completed'] else 'no',
            't_end_s': line['t_end_s'], 'agents': len(line['formation_rms_10_20s_m']),
            'in_formation_at_end': None if inf is None else ','.join(map(str, inf)),
            'floor': {True: 'PASS', False: 'FAIL', None: 'n/a'}[line['floor']],
            'rejected': line['rejected'], 'bag_lost': sum(line['bag_lost'].values()),
            'graph_vs_offline_m': None if gap is None or gap != gap else gap,
            'as_expected': 'yes' if expected else 'no'}


def fly_run(doc, duration_s, deadline, run_dir):
    """
    Fly one row of the matrix as a campaign run (the campaign's runner, in a Dask worker).

    The row is the document's ``fault`` key (set by the campaign's axis); the rest is the
    formation file. The row flies in a process of its own (``fault_matrix --fly-row``: rclpy
    and the harness never live in the worker), stopped with SIGTERM, then SIGKILL, past the
    deadline.

    :param doc: the run's formation document with its ``fault``.
    :param duration_s: sim seconds.
    :param deadline: monotonic time past which the flight is stopped, or None.
    :param run_dir: the run's folder (None: a temporary one, removed).
    :returns: dict: :data:`CAMPAIGN_METRICS`, and ``detail``, the row's whole line.
    :raises ValueError: for an unknown row.
    :raises RuntimeError: when the flight leaves no line.
    """
    from quad_campaign.runners import stop_session
    from quad_core.errors import TimeLimitExceeded
    doc = copy.deepcopy(doc)
    row = doc.pop('fault', None)
    if row not in ROWS:
        raise ValueError('fault %r: one of %s' % (row, ', '.join(ROWS)))
    temporary = run_dir is None
    run_dir = tempfile.mkdtemp(prefix='quad-fault-') if temporary else run_dir
    try:
        if os.path.exists(run_dir):         # (a run cut short before: flown again, whole)
            shutil.rmtree(run_dir)
        os.makedirs(run_dir)
        config = os.path.join(run_dir, 'formation_in.yaml')
        with open(config, 'w') as f:
            yaml.safe_dump(doc, f, sort_keys=False)
        cmd = [sys.executable, '-m', 'quad_bench.fault_matrix', '--fly-row', row, '--config',
               config, '--duration', repr(float(duration_s)), '--out', run_dir]
        with open(os.path.join(run_dir, 'row.log'), 'w') as log:
            proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                    start_new_session=True)
            try:
                proc.wait(None if deadline is None
                          else max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                stop_session(proc)
                raise TimeLimitExceeded('the row %r ran past the time limit' % row)
        try:
            with open(os.path.join(run_dir, 'line.json')) as f:
                line = json.load(f)
        except (OSError, ValueError):
            with open(os.path.join(run_dir, 'row.log')) as f:
                tail = f.read().strip().splitlines()[-3:]
            raise RuntimeError('the row %r left no line (exit %s): %s'
                               % (row, proc.returncode, ' | '.join(tail)))
    finally:
        if temporary:
            shutil.rmtree(run_dir, ignore_errors=True)
    return dict(row_metrics(line), detail=line)


def format_table(rows):
    """
    Return the matrix as a Markdown table.

    :param rows: the campaign's rows (``fault`` and :data:`CAMPAIGN_METRICS`).
    :returns: str.
    """
    out = ['| fault | detected after (s) | completed (exit) | agents in formation at end | '
           'floor (unhit agents RMS <= 5 cm) | rejected | bag lost | graph vs offline (m) |',
           '|---|---|---|---|---|---|---|---|']
    for r in rows:
        if r['status'] != 'ok':
            out.append('| %s | %s: %s | | | | | | |' % (r['fault'], r['status'], r['error']))
            continue
        exit_ok = '' if r['exit'] == r['expected_exit'] else ' (expected %d)' % (
            r['expected_exit'])
        inf = r['in_formation_at_end']
        agents = [int(a) for a in inf.split(',')] if inf else []
        gap = r['graph_vs_offline_m']
        out.append('| %s | %s | %s (%d%s) | %s | %s | %d | %d | %s |' % (
            r['fault'], r['detected'],
            'yes' if r['completed'] == 'yes' else 'no, t=%.2f s' % r['t_end_s'], r['exit'],
            exit_ok, 'n/a (the bag ends at t=%.2f s)' % r['t_end_s'] if inf is None
            else '%d/%d %s' % (len(agents), r['agents'], agents), r['floor'], r['rejected'],
            r['bag_lost'], 'n/a' if gap is None else '%.3g' % gap))
    return '\n'.join(out)


def matrix_campaign(rows, duration_s):
    """
    Return the shipped matrix campaign with its rows and duration.

    :param rows: keys of :data:`ROWS`, in the table's order.
    :param duration_s: sim seconds per flight.
    :returns: :class:`quad_campaign.campaign.Campaign`.
    """
    from quad_bringup.scenario import share_file
    from quad_campaign.campaign import load_campaign, with_axis_values
    c = load_campaign(share_file('quad_bench', 'campaigns', CAMPAIGN_FILE))
    return with_axis_values(c, {'fault': rows}, duration_s=float(duration_s))


def _fly_one_row(a):
    """``--fly-row``: one row, its line written to ``<out>/line.json`` (a campaign run)."""
    line = fly_row(a.fly_row, a.duration, a.out, a.figures, a.config)
    tmp = os.path.join(a.out, 'line.json.tmp')
    with open(tmp, 'w') as f:
        json.dump(line, f, indent=1)
    os.replace(tmp, os.path.join(a.out, 'line.json'))
    return 0


@closes_contexts_last
def main(argv=None):
    """Entry point of ``fault_matrix``."""
    ap = argparse.ArgumentParser(description='Fly the formation once per fault; print a table.')
    ap.add_argument('--rows', default=','.join(ROWS),
                    help='comma-separated rows (default: all): %s' % ', '.join(ROWS))
    ap.add_argument('--duration', type=float, default=20.0, help='sim seconds per flight')
    ap.add_argument('--out', default=None, help='folder (default runs/fault-matrix-<time>)')
    ap.add_argument('--figures', action='store_true',
                    help='draw each row\'s report figures (3 s a row; default: metrics, page '
                         'and table only)')
    ap.add_argument('--workers', type=int, default=1,
                    help='rows flown at once on the local cluster (default 1: one after the '
                    'other, as the detection times are wall times)')
    ap.add_argument('--scheduler', default=None, metavar='ADDRESS',
                    help='a running Dask scheduler (default: a local cluster)')
    ap.add_argument('--resume', action='store_true',
                    help='go on in --out: the rows cached there are not flown again')
    ap.add_argument('--fly-row', default=None, metavar='ROW', help=argparse.SUPPRESS)
    ap.add_argument('--config', default=None, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.fly_row is not None:
        return _fly_one_row(a)
    rows = [r.strip() for r in a.rows.split(',') if r.strip()]
    unknown = [r for r in rows if r not in ROWS]
    if unknown:
        print('error: unknown rows %s (known: %s)' % (unknown, ', '.join(ROWS)),
              file=sys.stderr)
        return 2
    from quad_campaign.cli import run_campaign
    out = a.out or os.path.join('runs', 'fault-matrix-' + time.strftime('%Y%m%d-%H%M%S'))
    campaign = matrix_campaign(rows, a.duration)
    if a.figures:
        print('note: --figures is for one row (--fly-row); the matrix\'s rows keep their '
              'metrics and pages', file=sys.stderr)
    for row in rows:
        print('--- %s: %s' % (row, ROWS[row].what), flush=True)
    table_rows, out = run_campaign(campaign.path, out, a.scheduler, a.workers, a.resume,
                                   campaign=campaign)
    with open(os.path.join(out, 'fault_matrix.json'), 'w') as f:
        json.dump([r.get('detail') for r in table_rows], f, indent=2)
    table = format_table(table_rows)
    with open(os.path.join(out, 'fault_matrix.md'), 'w') as f:
        f.write(table + '\n')
    print(table)
    print('matrix: %s' % os.path.join(out, 'fault_matrix.md'))
    return 0 if all(r['status'] == 'ok' and r['as_expected'] == 'yes'
                    for r in table_rows) else 1


if __name__ == '__main__':
    sys.exit(main())

"""
The fault matrix: the default formation flown once per fault, one table of what happened.

``scripts/fault_matrix.sh [--rows a,b] [--duration S] [--out DIR]`` flies the formation
(lock-step, clock at full speed) once per row of :data:`ROWS`, each in a free ROS domain and
its own run folder, injects the row's fault at 5 s of sim time from the harness, and prints:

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

The matrix is written to ``<out>/fault_matrix.json`` and ``fault_matrix.md``.
"""

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import time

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


class SecondClock(Fault):
    """A second /clock publisher: ticks 100 s ahead and at 0, 20 Hz for 2 s."""

    def __init__(self):
        super().__init__('a second /clock publisher: ticks 100 s ahead and at 0, 20 Hz for 2 s',
                         0)

    def start(self, h, inj):
        inj.pubs = [h.node.create_publisher(ClockMsg, names.CLOCK, CLOCK_QOS)]
        inj.until = inj.wall + 2.0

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
        inj.until = inj.wall + 1.0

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
        from /diagnostics; stamps topic -> sorted distinct stamps of its valid messages;
        end_ns the newest stamp in the bag.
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


def fly_row(row, duration_s, out_dir, figures=False):
    """
    Fly one row and return its line of the matrix.

    :param row: a key of :data:`ROWS`.
    :param duration_s: sim seconds.
    :param out_dir: the matrix's folder (the row's run folder is made inside).
    :param figures: draw the row's report figures too (its metrics and page are always made).
    :returns: dict.
    """
    run_dir = os.path.join(out_dir, row.replace(' ', '_'))
    domain = free_domain()
    inj = Injector(row, domain, run_dir)
    t0 = time.monotonic()
    metrics, passed = run_formation_flight(
        FlightOptions(duration_s=duration_s, rtf=0.0, run_dir=run_dir, domain_id=domain,
                      progress=False, figures=figures), on_spin=inj)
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


def format_table(lines):
    """
    Return the matrix as a Markdown table.

    :param lines: from :func:`fly_row`.
    :returns: str.
    """
    out = ['| fault | detected after (s) | completed (exit) | agents in formation at end | '
           'floor (unhit agents RMS <= 5 cm) | rejected | bag lost | graph vs offline (m) |',
           '|---|---|---|---|---|---|---|---|']
    for ln in lines:
        exit_ok = '' if ln['exit'] == ln['expected_exit'] else ' (expected %d)' % (
            ln['expected_exit'])
        gap = ln.get('graph_vs_offline_m')
        inf = ln['in_formation_at_end']
        out.append('| %s | %s | %s (%d%s) | %s | %s | %d | %s | %s |' % (
            ln['fault'], ln['detected_after'] or 'not detected',
            'yes' if ln['completed'] else 'no, t=%.2f s' % ln['t_end_s'], ln['exit'],
            exit_ok, 'n/a (the bag ends at t=%.2f s)' % ln['t_end_s'] if inf is None
            else '%d/5 %s' % (len(inf), inf),
            {True: 'PASS', False: 'FAIL', None: 'n/a'}[ln['floor']], ln['rejected'],
            sum(ln['bag_lost'].values()) if ln['bag_lost'] else 0,
            'n/a' if gap is None or gap != gap else '%.3g' % gap))
    return '\n'.join(out)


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
    a = ap.parse_args(argv)
    rows = [r.strip() for r in a.rows.split(',') if r.strip()]
    unknown = [r for r in rows if r not in ROWS]
    if unknown:
        print('error: unknown rows %s (known: %s)' % (unknown, ', '.join(ROWS)),
              file=sys.stderr)
        return 2
    out = a.out or os.path.join('runs', 'fault-matrix-' + time.strftime('%Y%m%d-%H%M%S'))
    os.makedirs(out, exist_ok=True)
    lines = []
    for row in rows:
        print('--- %s: %s' % (row, ROWS[row].what), flush=True)
        lines.append(fly_row(row, a.duration, out, a.figures))
        with open(os.path.join(out, 'fault_matrix.json'), 'w') as f:
            json.dump(lines, f, indent=2)
    table = format_table(lines)
    with open(os.path.join(out, 'fault_matrix.md'), 'w') as f:
        f.write(table + '\n')
    print(table)
    print('matrix: %s' % os.path.join(out, 'fault_matrix.md'))
    return 0 if all(ln['exit'] == ln['expected_exit']
                    and (ln['completed'] or ln['fault'] == 'kill clock')
                    and ln['floor'] is not False for ln in lines) else 1


if __name__ == '__main__':
    sys.exit(main())

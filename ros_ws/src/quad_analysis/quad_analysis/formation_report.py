"""
Report of a formation run from its bag: metrics and figures like thesis Figures 4.3-4.6.

Works on a bag written by the project's recorder (also one cut short by SIGKILL: the splits
listed in its metadata.yaml) or by ``ros2 bag record`` of the same topics, MCAP or SQLite3.
Messages are deserialised with the Jazzy type store of ``rosbags``; all times are the
messages' header stamps (sim time). The offline lock-step run of the same configuration is
drawn beside the graph's (dashed) and its metrics reported.
"""

import os

import numpy as np

from quad_core import names
from quad_core.health import transitions
from quad_core.msgs import odometry_to_state, reference_from_msg, stamp_to_ns, wrench_to_command
from quad_core.rotations import quat_yaw
from quad_recorder.bag import read_messages

from .metrics import (collisions, estimate_errors, format_value, formation_errors,
                      formation_metrics, nanmax)
from .plotting import agent_colors, agent_label, agent_legend, plot_engine_overlay, plt


def read_bag(bag_dir, n, partial=False):
    """
    Read a formation bag into arrays at the stamps every agent has.

    :param bag_dir: bag directory.
    :param n: number of agents.
    :param partial: a run with faults: every stamp at which some agent has its odometry,
        NaN where an agent has no odometry, estimate or command or the leader no sample;
        ``flown`` (stamps x agents, bool) says which agents have odometry.
    :returns: dict of arrays like :func:`quad_offline.lockstep.run_formation`.
    :raises ValueError: when no instant has every agent's samples (any agent's, partial).
    """
    bag = _BagSamples(n)
    for topic, _, m in read_messages(bag_dir, names.formation_topics(n)):
        bag.add(topic, m)
    stamps = bag.stamps(partial)
    if not stamps:
        raise ValueError('%s: no instant with leader, odometry, estimate and command of '
                         '%s agent' % (bag_dir, 'any' if partial else 'every'))
    return bag.arrays(stamps)


class _BagSamples:
    """A formation bag's samples by stamp (ns): per agent, the leader's, the switches."""

    def __init__(self, n):
        self.n = n
        self.odom, self.est, self.cmd, self.att = ([dict() for _ in range(n)]
                                                   for _ in range(4))
        self.leader, self.switches, self.diagnostics, self.counters = {}, [], [], {}
        self.flown = None

    def add(self, topic, m):
        """Keep the sample of one message of ``topic``."""
        if topic == names.DIAGNOSTICS:
            self.diagnostics += diagnostic_reports(m)
            for st in m.status:         # each node's newest counters
                self.counters[st.name] = {kv.key: kv.value for kv in st.values}
        elif topic == names.TOPOLOGY_CURRENT:
            index, since = names.decode_current(m.data)
            self.switches.append((since, index - 1))
        elif topic == names.LEADER_STATE:
            parsed = reference_from_msg(m)
            if parsed:
                self.leader[parsed[0]] = (parsed[1].p, parsed[1].psi)
        else:
            agent = names.agent_of_topic(topic)
            if agent is not None:
                self._add_agent(agent[0] - 1, agent[1], m)

    def _add_agent(self, i, kind, m):
        if kind == names.ODOM:
            parsed = odometry_to_state(m)
            if parsed:
                self.odom[i][parsed[0]] = (parsed[1].p, float(quat_yaw(parsed[1].q)))
        elif kind == names.ESTIMATE:
            parsed = reference_from_msg(m)
            if parsed:
                self.est[i][parsed[0]] = (parsed[1].p, parsed[1].psi)
        elif kind == names.CMD_WRENCH:
            t_ns, f, _ = wrench_to_command(m)
            self.cmd[i][t_ns] = f
        elif kind == names.ATTITUDE_ERROR:
            self.att[i][stamp_to_ns(m.header.stamp)] = np.array([m.vector.x, m.vector.y,
                                                                 m.vector.z])

    def stamps(self, partial):
        """
        Return the stamps of the arrays, sorted (see :func:`read_bag`'s ``partial``).

        With ``partial``, the samples an agent misses at them are filled with NaN (``flown``
        keeps the stamps of each agent's own odometry).
        """
        self.flown = [set(o) for o in self.odom]
        if not partial:
            stamps = set(self.leader)
            for i in range(self.n):
                stamps &= set(self.odom[i]) & set(self.est[i]) & set(self.cmd[i])
            return sorted(stamps)
        stamps = sorted(set().union(*self.flown))
        nan3 = np.full(3, np.nan)
        for d, blank in [(d, (nan3, np.nan)) for d in self.odom + self.est + [self.leader]] + [
                (d, np.nan) for d in self.cmd]:
            for s in stamps:
                d.setdefault(s, blank)
        return stamps

    def graph_at(self, t):
        """Return the index of the digraph in force at ``t`` (s)."""
        k = 0
        for since, idx in sorted(self.switches):
            if since <= t + 1e-9:
                k = idx
        return k

    def arrays(self, stamps):
        """Return :func:`read_bag`'s dict at ``stamps`` (after :meth:`stamps`)."""
        n, odom, est, cmd, leader = self.n, self.odom, self.est, self.cmd, self.leader
        flown = self.flown
        zero3 = np.zeros(3)
        return {
            't': np.array(stamps) * 1e-9,
            'p': np.array([[odom[i][s][0] for i in range(n)] for s in stamps]),
            'psi': np.array([[odom[i][s][1] for i in range(n)] for s in stamps]),
            'thrust': np.array([[cmd[i][s] for i in range(n)] for s in stamps]),
            'est_p': np.array([[est[i][s][0] for i in range(n)] for s in stamps]),
            'est_psi': np.array([[est[i][s][1] for i in range(n)] for s in stamps]),
            'p0': np.array([leader[s][0] for s in stamps]),
            'psi0': np.array([leader[s][1] for s in stamps]),
            'graph': np.array([self.graph_at(s * 1e-9) for s in stamps]),
            'att_err': np.array([[self.att[i].get(s, zero3) for i in range(n)]
                                 for s in stamps]),
            'flown': np.array([[s in flown[i] for i in range(n)] for s in stamps]),
            'diagnostics': sorted(self.diagnostics, key=lambda r: r[0]),
            'counters': self.counters,
        }


def diagnostic_reports(msg):
    """
    Return the statuses of a ``diagnostic_msgs/DiagnosticArray`` as report tuples.

    :param msg: deserialised message (rosbags or rclpy; the level is a byte or an int).
    :returns: list of (t_ns, name, level, message).
    """
    t_ns = stamp_to_ns(msg.header.stamp)
    out = []
    for st in msg.status:
        level = st.level
        level = level[0] if isinstance(level, (bytes, bytearray)) else int(level)
        out.append((t_ns, st.name, level, st.message))
    return out


#: the floor below the formation's path: the thesis's scenario flies down to z = -1 m, so
#: z = 0 is no floor there; a vehicle has hit the ground once it is this far below the lowest
#: point of the path the formation is asked to fly (the leader's plus the offsets)
GROUND_BELOW_PATH_M = 1.0


def ground_level(g, offsets):
    """
    Return the ground's z: :data:`GROUND_BELOW_PATH_M` below the lowest desired position.

    :param g: arrays of :func:`read_bag`.
    :param offsets: d_i0.
    :returns: float (m).
    """
    z = g['p0'][:, 2][:, None] + np.asarray(offsets)[None, :, 2]
    return float(np.nanmin(z)) - GROUND_BELOW_PATH_M


def planned_ground_level(cfg, duration_s):
    """
    Return the ground's z before a flight, from the leader's path (:func:`ground_level`'s).

    The leader's trajectory sampled at every exchange period of the flight, the lowest
    desired position, :data:`GROUND_BELOW_PATH_M` below: where MuJoCo's ground plane lies.

    :param cfg: formation config.
    :param duration_s: sim seconds.
    :returns: float (m).
    """
    from quad_core.trajectories import make_trajectory
    traj = make_trajectory(cfg.leader_trajectory)
    steps = int(round(duration_s * cfg.estimator_rate_hz))
    z = min(traj.sample(k / cfg.estimator_rate_hz).p[2] for k in range(steps + 1))
    return float(z + np.min(np.asarray(cfg.offsets)[:, 2])) - GROUND_BELOW_PATH_M


def ground_hits(g, agents, ground_z_m):
    """
    Return when each of ``agents`` first reached the ground after its fault.

    :param g: arrays of :func:`read_bag`.
    :param agents: agent number (1-based) -> fault time (s).
    :param ground_z_m: the ground's z (:func:`ground_level`).
    :returns: dict agent (str) -> {fault_s, z_at_fault_m, ground_hit_s (or None), z_min_m,
        impact_speed_mps: the speed of descent over the sample before it reached the ground
        (or None)}.
    """
    out = {}
    for i, t_f in sorted(agents.items()):
        k = g['t'] >= t_f - 1e-9
        z = g['p'][k, i - 1, 2]
        ok = np.isfinite(z)
        if not ok.any():
            continue
        t, z = g['t'][k][ok], z[ok]
        hit = np.nonzero(z <= ground_z_m)[0]
        out[str(i)] = {'fault_s': round(float(t_f), 3), 'z_at_fault_m': round(float(z[0]), 3),
                       'ground_hit_s': round(float(t[hit[0]]), 3) if len(hit) else None,
                       'z_min_m': round(float(z.min()), 3),
                       'impact_speed_mps': impact_speed(t, z, hit[0]) if len(hit) else None}
    return out


def impact_speed(t, z, k):
    """
    Return the speed of descent into sample ``k`` (m/s, over the sample before it).

    :param t: times (s).
    :param z: heights (m).
    :param k: the first sample at or below the ground.
    :returns: float, or None for the first sample.
    """
    if k == 0 or t[k] <= t[k - 1]:
        return None
    return round(float((z[k - 1] - z[k]) / (t[k] - t[k - 1])), 3)


def load_summary(g, diagnostics, ground_z_m):
    """
    Return what a graph slower than its clock did to the flight (free-running).

    :param g: arrays of :func:`read_bag` (``counters``: each node's newest ``/diagnostics``
        values).
    :param diagnostics: the run's :func:`quad_core.health.transitions`.
    :param ground_z_m: the ground's z (:func:`ground_level`).
    :returns: dict: ``late_periods`` (simulator node -> [late, flown]: periods flown on a
        command older than its ``late_command_s``), ``overloaded`` (the nodes that reported
        they cannot keep up, with when first), ``failsafe`` (when a vehicle's failsafe took
        over: [{t_s, node, what}]), ``ground_hit_s`` (agent -> when it first reached the
        ground, agents that did).
    """
    late = {name: [int(c['late_command_periods']), int(c['periods_flown'])]
            for name, c in sorted(g['counters'].items()) if 'periods_flown' in c}
    overloaded, failsafe = {}, []
    for d in diagnostics:
        if d['level'] == 'ERROR' and 'cannot keep up' in d['what']:
            overloaded.setdefault(d['node'], d['t_s'])
        if d['what'].startswith('failsafe'):
            failsafe.append({k: d[k] for k in ('t_s', 'node', 'what')})
    hits = {}
    for i in range(g['p'].shape[1]):
        k = np.nonzero(g['p'][:, i, 2] <= ground_z_m)[0]
        if len(k):
            hits[str(i + 1)] = round(float(g['t'][k[0]]), 3)
    return {'late_periods': late, 'overloaded': overloaded, 'failsafe': failsafe,
            'ground_hit_s': hits}


def reconvergence(g, agents, tol_m=0.05, hold_s=0.5):
    """
    Return how each respawned estimator's estimate came back to the leader.

    :param g: arrays of :func:`read_bag`.
    :param agents: agent (1-based) -> time (s) its respawned estimator published again.
    :param tol_m: error bound.
    :param hold_s: how long the error must stay within it.
    :returns: dict agent (str) -> {back_s, error_at_back_m, reconverged_s (or None)}.
    """
    err = estimate_errors(g)
    out = {}
    for i, t_b in sorted(agents.items()):
        k = np.nonzero((g['t'] >= t_b - 1e-9) & np.isfinite(err[:, i - 1]))[0]
        if not len(k):
            continue
        t, e = g['t'][k], err[k, i - 1]
        found = None
        for j in np.nonzero(e <= tol_m)[0]:
            span = (t >= t[j]) & (t <= t[j] + hold_s)
            if np.all(e[span] <= tol_m) and t[-1] >= t[j] + hold_s - 1e-9:
                found = float(t[j])
                break
        out[str(i)] = {'back_s': round(float(t_b), 3), 'error_at_back_m': round(float(e[0]), 3),
                       'reconverged_s': None if found is None else round(found, 3)}
    return out


def plot_timeline(g, offsets, events, path):
    """
    Draw the formation error of every agent over time with the run's faults and diagnostics.

    :param g: arrays of :func:`read_bag`.
    :param offsets: d_i0.
    :param events: dicts ``{t_s, node, what}`` (``level`` for diagnostics; none for the
        harness's own faults).
    :param path: PNG to write.
    """
    err = formation_errors(g, offsets)
    colors = agent_colors(err.shape[1])
    fig, ax = plt.subplots(figsize=(10, 5))
    for i in range(err.shape[1]):
        ax.semilogy(g['t'], np.maximum(err[:, i], 1e-4), color=colors[i], lw=1,
                    label=agent_label(i, None, err.shape[1]))
    style = {None: ('r', '-'), 'ERROR': ('tab:orange', '-'), 'WARN': ('goldenrod', ':'),
             'OK': ('tab:green', ':'), 'STALE': ('0.5', ':')}
    shown = set()
    for e in events:
        if e.get('t_s') is None:
            continue
        c, ls = style.get(e.get('level'), ('0.5', ':'))
        key = e.get('level') or 'fault'
        ax.axvline(e['t_s'], color=c, ls=ls, lw=1.2,
                   label=None if key in shown else key.lower())
        shown.add(key)
        ax.text(e['t_s'], 1.0, ' %s: %s' % (e['node'], e['what'])[:60], rotation=90,
                va='top', fontsize=6, color=c, transform=ax.get_xaxis_transform())
    ax.set_xlabel('t (s)')
    ax.set_ylabel('|p_i - p_0 - d_i0| (m)')
    ax.set_title('Formation error with faults (red) and diagnostics (ERROR orange, WARN '
                 'dotted)')
    agent_legend(ax, err.shape[1], ncol=4, loc='lower right')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _three_axes(runs, colors, values, ylabel, title, leader=None):
    """
    Draw one quantity's x, y and z (or roll, pitch, yaw) per agent, each run's line style.

    :param runs: (log, line style, line width, name) per run, the graph's first.
    :param colors: one colour per agent.
    :param values: ``values(log)`` -> array (stamps, agents, 3).
    :param ylabel: ``ylabel(component)`` -> str.
    :param title: the figure's title.
    :param leader: a log whose leader position is drawn too, or None.
    :returns: the figure.
    """
    n = len(colors)
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for ax_i, ax in enumerate(axes):
        if leader is not None:
            ax.plot(leader['t'], leader['p0'][:, ax_i], 'k', lw=2.2, label='leader')
        for log, ls, lw, name in runs:
            v = values(log)
            for i in range(n):
                ax.plot(log['t'], v[:, i, ax_i], ls, lw=lw, color=colors[i],
                        label=agent_label(i, name, n, log is runs[0][0]))
        ax.set_ylabel(ylabel(ax_i))
    axes[0].set_title(title)
    agent_legend(axes[0], n)
    axes[-1].set_xlabel('t (s)')
    return fig


def _top_view(graph, colors):
    """
    Draw the top view: every agent's path, and the formation every 2 s around the leader.

    :param graph: arrays of the node-graph run.
    :param colors: one colour per agent.
    :returns: the figure.
    """
    n = len(colors)
    fig, ax = plt.subplots(figsize=(7, 9))
    ax.plot(graph['p0'][:, 0], graph['p0'][:, 1], 'k', lw=2, label='leader')
    for i in range(n):
        ax.plot(graph['p'][:, i, 0], graph['p'][:, i, 1], color=colors[i], lw=1,
                label=agent_label(i, None, n))
    t = graph['t']
    for tk in np.arange(0.0, t[-1] + 1e-9, 2.0):
        k = int(np.argmin(np.abs(t - tk)))
        ring = np.vstack([graph['p'][k, :, :2], graph['p'][k, :1, :2]])
        ax.plot(ring[:, 0], ring[:, 1], ':', color='0.4', lw=0.8)
        ax.plot(*graph['p0'][k, :2], 'k.', ms=6)
    ax.set_aspect('equal')
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.set_title('Top view: formation every 2 s (dotted) around the leader')
    agent_legend(ax, n, ncol=1)
    return fig


def plot_engines(mujoco, native, offsets, path):
    """
    Overlay a MuJoCo run's formation errors on its native twin's, and their distance.

    :param mujoco: the run's arrays (the node graph on MuJoCo).
    :param native: the same file flown offline on the native model.
    :param offsets: d_i0.
    :param path: PNG file.
    :returns: ``path`` (:func:`quad_analysis.plotting.plot_engine_overlay`).
    """
    idx = np.clip(np.searchsorted(native['t'], mujoco['t'] - 1e-9), 0, len(native['t']) - 1)
    return plot_engine_overlay(
        mujoco['t'], formation_errors(mujoco, offsets),
        formation_errors(native, offsets)[idx],
        np.linalg.norm(mujoco['p'] - native['p'][idx], axis=2), path)


def plot_report(graph, offline, offsets, out_dir):
    """
    Write the figures (PNG) of a run.

    :param graph: arrays of the node-graph run.
    :param offline: arrays of the offline run (or None).
    :param offsets: d_i0.
    :param out_dir: folder.
    :returns: list of written paths.
    """
    n = graph['p'].shape[1]
    colors = agent_colors(n)
    out = []

    def save(fig, name):
        path = os.path.join(out_dir, name)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        out.append(path)

    runs = [(graph, '-', 1.4, 'graph')] + ([(offline, '--', 0.9, 'offline')] if offline else [])
    save(_three_axes(runs, colors, lambda log: log['est_p'], lambda k: '%s (m)' % 'xyz'[k],
                     'Figure 4.3: position estimates of the virtual leader', leader=graph),
         'fig4_3_position_estimates.png')

    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(graph['t'], graph['psi0'], 'k', lw=2.2, label='leader')
    for log, ls, lw, name in runs:
        for i in range(n):
            ax.plot(log['t'], log['est_psi'][:, i], ls, lw=lw, color=colors[i],
                    label=agent_label(i, name, n, log is graph))
    ax.set_title('Figure 4.4: yaw estimates of the virtual leader')
    ax.set_xlabel('t (s)')
    ax.set_ylabel('yaw (rad)')
    agent_legend(ax, n)
    save(fig, 'fig4_4_yaw_estimates.png')

    save(_three_axes(runs, colors, lambda log: log['p'] - log['est_p'] - offsets[None],
                     lambda k: 'e_%s (m)' % 'xyz'[k],
                     'Figure 4.5: position tracking errors p_i - p^_i - d_i0'),
         'fig4_5_position_tracking_errors.png')
    save(_three_axes(runs, colors, lambda log: log['att_err'],
                     lambda k: '%s error (rad)' % ('roll', 'pitch', 'yaw')[k],
                     'Figure 4.6: attitude tracking errors Theta - Theta_d'),
         'fig4_6_attitude_tracking_errors.png')

    save(_top_view(graph, colors), 'top_view.png')
    return out


def make_report(g, out_dir, cfg, off=None, faults=(), fell=None, back=None, figures=True,
                video=False, native=None):
    """
    Compute the metrics of a run and of its offline reference, draw the figures.

    :param g: the run's arrays (:func:`read_bag`).
    :param out_dir: folder for the figures.
    :param cfg: formation config (from :func:`quad_bringup.scenario.formation_config`).
    :param off: the offline run of the same configuration
        (:func:`quad_offline.lockstep.run_formation`), drawn and compared, or None.
    :param faults: the harness's faults (drawn on the timeline).
    :param fell: agent -> time (s) its controller or simulator died: ``ground_hit`` says
        when it reached the ground (``ground_z_m``, :func:`ground_level`).
    :param back: agent -> time (s) its respawned estimator published again: ``reconverged``
        says when its estimate was back within 5 cm (:func:`reconvergence`).
    :param figures: draw the figures (False: the metrics only, ``figures`` empty; a batch
        of flights, such as the fault matrix's, is read from its table).
    :param native: a MuJoCo run's offline twin on the native model (the same file, no
        ground), or None: compared (``max_mujoco_vs_native_position_m``, per agent the
        formation RMS) and overlaid (``engines.png``).
    :param video: also render ``flight.mp4`` (:mod:`quad_analysis.video`; ``video`` is its
        file name, or None with ``video_unavailable`` saying why).
    :returns: dict with ``graph`` and ``offline`` metrics (each with its smallest
        separation between two vehicles), ``collisions`` (pairs whose spheres of the
        vehicle's ``collision_radius_m`` met, :func:`quad_analysis.metrics.collisions`),
        ``diagnostics`` (the moments a node's ``/diagnostics`` level or message changed),
        ``figures`` (file names relative to ``out_dir``, so the folder can be moved or given
        as a relative path), ``run_dir``.
    """
    res = {'run_dir': out_dir, 'graph': formation_metrics(g, cfg.offsets),
           'samples': int(len(g['t'])),
           'offline': formation_metrics(off, cfg.offsets) if off else None}
    if off:
        idx = np.clip(np.searchsorted(off['t'], g['t'] - 1e-9), 0, len(off['t']) - 1)
        res['max_graph_vs_offline_position_m'] = nanmax(
            np.linalg.norm(g['p'] - off['p'][idx], axis=2))
        res['max_graph_vs_offline_estimate_m'] = nanmax(
            np.linalg.norm(g['est_p'] - off['est_p'][idx], axis=2))
    if native:
        idx = np.clip(np.searchsorted(native['t'], g['t'] - 1e-9), 0, len(native['t']) - 1)
        res['max_mujoco_vs_native_position_m'] = nanmax(
            np.linalg.norm(g['p'] - native['p'][idx], axis=2))
        res['native'] = formation_metrics(native, cfg.offsets)
    res['diagnostics'] = transitions(g['diagnostics'])
    res['diagnostics_reports_n'] = len(g['diagnostics'])
    radius = (getattr(cfg, 'vehicle', None) or {}).get('collision_radius_m')
    res['collision_radius_m'] = radius
    # (a collision: two vehicles' spheres met, a fault of the flight)
    res['collisions'] = collisions(g, radius) if radius else []
    res['ground_z_m'] = round(ground_level(g, cfg.offsets), 3)
    if fell:
        res['ground_hit'] = ground_hits(g, fell, res['ground_z_m'])
    res['load'] = load_summary(g, res['diagnostics'], res['ground_z_m'])
    if back:
        res['reconverged'] = reconvergence(g, back)
    res['figures'] = []
    if video:
        res.update(_video(g, cfg, out_dir, res['ground_z_m']))
    if not figures:
        return res
    res['figures'] = plot_report(g, off, cfg.offsets, out_dir)
    if native:
        res['figures'].append(plot_engines(g, native, cfg.offsets,
                                           os.path.join(out_dir, 'engines.png')))
    timeline = os.path.join(out_dir, 'fault_timeline.png')
    events = sorted(list(faults) + res['diagnostics'] + [
        {'t_s': c['t_s'], 'node': 'agents %d, %d' % tuple(c['agents']), 'what': 'collision',
         } for c in res['collisions']], key=lambda e: e['t_s'] or 0.0)
    plot_timeline(g, cfg.offsets, events, timeline)
    res['figures'].append(timeline)
    res['figures'] = [os.path.relpath(f, out_dir) for f in res['figures']]
    return res


def _video(g, cfg, out_dir, ground_z_m):
    """Render ``flight.mp4`` of the run; return ``video`` (and why not, when it cannot)."""
    from quad_core.vehicles import load_vehicle
    from .video import VideoUnavailable, render_video
    name = (getattr(cfg, 'vehicle', None) or {}).get('vehicle')
    arm = (load_vehicle(name)['arm_length_m'] if name else None) or 0.2
    try:
        frames = render_video(g, cfg.graphs, ground_z_m, os.path.join(out_dir, 'flight.mp4'),
                              arm)
    except VideoUnavailable as exc:
        print('warning: %s; the flight goes on without a video' % exc)
        return {'video': None, 'video_unavailable': str(exc)}
    return {'video': 'flight.mp4', 'video_frames': frames}


def format_metrics(res):
    """
    Return a printable summary of :func:`make_report`'s result.

    :param res: result dict.
    :returns: str.
    """
    lines = []
    for run in ('graph', 'offline'):
        m = res.get(run)
        if not m:
            continue
        lines.append('%s:' % ('node graph' if run == 'graph' else 'offline lock-step'))
        for k, v in m.items():
            if isinstance(v, list):
                v = '; '.join('%.4g' % x if isinstance(x, float) else format_value(x)
                              for x in v)
            elif isinstance(v, float):
                v = '%.4g' % v
            lines.append('  %-40s %s' % (k, v))
    for k in ('samples', 'max_graph_vs_offline_position_m', 'max_graph_vs_offline_estimate_m'):
        if k in res:
            lines.append('%-42s %s' % (k, res[k]))
    if res.get('figures'):
        lines.append('figures: %s' % ', '.join(os.path.basename(f) for f in res['figures']))
    return '\n'.join(lines)

"""
The main job: the Chapter 4 formation as a ROS 2 node graph, recorded and reported.

Runs the formation description (:func:`quad_bringup.graph.formation_graph`: the clock, the
topology manager, the virtual leader, per agent a simulator, a controller in formation mode
and an estimator, plus the recorder) through the harness, shows progress (sim time,
real-time factor, worst estimation and formation error, current graph), ends by itself after
the duration, stops every process, and leaves in the run folder the bag, ``metrics.json``,
the figures and the process logs (:mod:`quad_bringup.reports` makes the report,
with the offline run beside the graph's). ``--print-graph`` prints the ``ros2 run`` command
line of every node instead.
"""

import argparse
import dataclasses
import json
import os
import shutil
import signal
import sys
import tempfile
import time

import yaml

from quad_analysis.formation_report import format_metrics
from quad_analysis.html_report import write_report
from quad_analysis.metrics import formation_floors, formation_floors_pass
from quad_core.config import ConfigError, load_yaml
from quad_core.errors import StartTimeout
from quad_topology.formation_config import flown_vehicle_section, gain_warnings
from quad_topology.graphs import cut_off_intervals

from .graph import LAYOUTS, formation_graph
from .cli import add_physics_argument, add_run_arguments, add_vehicle_argument
from .domains import closes_contexts_last, free_domain
from .harness import Harness
from .hosts import (PLAN_LOCKSTEP_WAIT_S, PLAN_RECEIVER_WAIT_S, PLAN_SUBSCRIBE_AHEAD_S,
                    load_plan)
from .observers import FormationObserver
from .procs import isolated_env
from .reports import formation_report
from .scenario import share_file


def default_run_dir(host=None):
    """Return the default run folder, ``runs/formation-<time>[-<host>]`` (relative)."""
    return os.path.join('runs', 'formation-' + time.strftime('%Y%m%d-%H%M%S')
                        + ('-' + host if host else ''))


@dataclasses.dataclass(frozen=True)
class FlightOptions:
    """
    What a formation flight is asked to do: the command line's options, checked once.

    Built by :meth:`from_args` from ``formation_flight``'s command line, or directly by a tool
    that flies formations (the fault matrix, the free-running benchmark).
    """

    #: formation YAML (None: the installed one)
    config: str = None
    #: sim seconds
    duration_s: float = 20.0
    #: real-time factor of the clock (0: as fast as possible)
    rtf: float = 1.0
    #: output folder (None: ``runs/formation-<time>``)
    run_dir: str = None
    #: ROS_DOMAIN_ID (None: the environment's, or 0; ``'auto'``: a free one)
    domain_id: object = None
    #: print progress lines
    progress: bool = True
    #: process layout (:data:`quad_bringup.graph.LAYOUTS`)
    layout: str = 'per-node'
    #: lock-step stepping (False: free-running, the clock paced by wall time, nobody waits,
    #: every node acts on the newest data it holds)
    lockstep: bool = True
    #: start a dead node again (:class:`quad_bringup.harness.Harness`)
    respawn: bool = False
    #: a host plan (:mod:`quad_bringup.hosts`): start only ``host``'s nodes
    plan: str = None
    #: this host's name in the plan
    host: str = None
    #: run the markers node (``/formation/markers``, recorded)
    markers: bool = False
    #: serve the live view (Foxglove WebSocket) on this port, or None
    view_port: int = None
    #: ``max_bag_duration_s`` / ``max_bag_size_mb`` of the bag's MCAP files (None: one file)
    bag_limits: dict = None
    #: what :func:`probe_rtf` measured when ``rtf`` came from it (kept in the metrics)
    rtf_auto: dict = None
    #: draw the report's figures (False: metrics and the page without them)
    figures: bool = True
    #: every simulator's physics engine (``native``, ``mujoco``), or None: the file's
    physics: str = None
    #: every vehicle's file by name (``crazyflie2``, :mod:`quad_core.vehicles`), or None: the
    #: formation file's
    vehicle: str = None
    #: render ``flight.mp4`` from the bag (:mod:`quad_analysis.video`)
    video: bool = False

    @classmethod
    def from_args(cls, a, rtf_auto=None):
        """
        Return the options of ``formation_flight``'s parsed command line ``a``.

        :param a: argparse namespace.
        :param rtf_auto: the probe's result when ``--rtf auto`` chose the pace.
        :returns: FlightOptions.
        """
        return cls(config=a.config, duration_s=a.duration, rtf=a.rtf, run_dir=a.run_dir,
                   domain_id=a.domain_id, layout=a.layout, lockstep=not a.no_lockstep,
                   respawn=a.respawn, plan=a.plan, host=a.host, markers=a.markers,
                   view_port=a.port if a.view else None,
                   bag_limits={'max_bag_duration_s': a.max_bag_duration,
                               'max_bag_size_mb': a.max_bag_size},
                   rtf_auto=rtf_auto, figures=not a.no_figures, physics=a.physics,
                   vehicle=a.vehicle, video=a.video)

    def graph(self, bag_dir):
        """
        Return the graph description these options fly.

        :param bag_dir: where the recorder writes the bag.
        :returns: :class:`quad_bringup.graph.GraphSpec`.
        """
        return formation_graph(self.config, self.duration_s, self.rtf, bag_dir=bag_dir,
                               layout=self.layout, lockstep=self.lockstep,
                               markers=self.markers, view_port=self.view_port,
                               bag_limits=self.bag_limits,
                               extra_estimator_params=plan_estimator_params(self.plan),
                               physics=self.physics, vehicle=self.vehicle)

    def check(self, run_dir):
        """
        Refuse options that cannot fly, before anything starts.

        :param run_dir: the run folder the flight would use.
        :raises ConfigError: naming the option.
        """
        if self.plan is not None and self.host is None:
            raise ConfigError('--plan needs --host NAME (which of the plan\'s hosts this is)')
        if os.path.exists(os.path.join(run_dir, 'bag')):
            raise ConfigError('run folder %s already holds a bag: choose another --run-dir '
                              '(nothing was started)' % run_dir)
        if not self.lockstep and not self.rtf > 0.0:
            raise ConfigError('--no-lockstep needs a wall-time pace: --rtf > 0 (got %r)'
                              % self.rtf)


def write_flown_file(src, dst, opts):
    """
    Keep the formation file that flies in the run folder, as it flies.

    A copy; with ``--vehicle`` or ``--physics`` the file's YAML with its ``vehicle`` section as
    they set it (:func:`quad_topology.formation_config.flown_vehicle_section`).

    :param src: the formation file.
    :param dst: the run folder's ``formation.yaml``.
    :param opts: :class:`FlightOptions`.
    """
    if opts.vehicle is None and opts.physics is None:
        shutil.copy(src, dst)
        return
    doc = load_yaml(src)
    doc['vehicle'] = flown_vehicle_section(doc.get('vehicle'), opts.vehicle, opts.physics)
    with open(dst, 'w') as f:
        f.write('# %s, with --vehicle %s --physics %s (formation_flight)\n'
                % (os.path.basename(src), opts.vehicle or '(the file\'s)',
                   opts.physics or '(the file\'s)'))
        yaml.safe_dump(doc, f, sort_keys=False)


def run_formation_flight(opts, on_spin=None):
    """
    Fly the formation as a node graph, then report.

    :param opts: :class:`FlightOptions`.
    :param on_spin: optional ``on_spin(harness)`` after every spin of the harness (the fault
        matrix injects its faults there).
    :returns: (metrics dict, passed bool); ``metrics['faults']`` lists what the harness's
        fault policy recorded (:class:`quad_bringup.run_loop.RunResult`). On a host of a
        plan without the clock this only runs its nodes until the flight ends
        (:func:`run_host_share`), and returns (its summary, True).
    :raises ConfigError: for a malformed formation file or a run folder that already holds a
        bag (before anything starts).
    """
    run_dir = opts.run_dir or default_run_dir(opts.host)
    opts.check(run_dir)
    graph = opts.graph(os.path.join(run_dir, 'bag'))
    cfg = graph.config['cfg']
    plan = load_plan(opts.plan, graph) if opts.plan is not None else None
    if plan is not None:
        plan.check_host(opts.host)
        if opts.host != plan.report_host:
            return run_host_share(graph, plan, opts.host, run_dir, opts.domain_id,
                                  opts.respawn), True
    for w in gain_warnings(cfg):
        print('WARNING: ' + w, flush=True)
    os.makedirs(run_dir, exist_ok=True)
    write_flown_file(graph.config['path'], os.path.join(run_dir, 'formation.yaml'), opts)
    with Harness(graph, run_dir, opts.domain_id, FormationObserver(cfg.n, cfg.offsets),
                 opts.progress, respawn=opts.respawn, plan=plan, host=opts.host) as h:
        run = h.run(on_spin=on_spin)
    if run.interrupted:
        print('making the report of the %.2f s flown (Ctrl-C again ends at once)'
              % run.sim_s, flush=True)
    # (free-running, a graph that cannot keep up may leave an agent without a command at any
    # instant: the report covers what each agent has, as after a fault)
    metrics = formation_report(os.path.join(run_dir, 'bag'), run_dir, cfg,
                               partial=bool(run.faults) or run.interrupted or not opts.lockstep,
                               faults=run.faults,
                               fell=vehicles_left(run.faults, graph),
                               back=estimators_back(run.faults, graph), figures=opts.figures,
                               video=opts.video)
    _add_run_metrics(metrics, run, graph, opts)
    if plan is not None:
        metrics['hosts'] = {n.name: plan.host_of(n.name) for n in graph.nodes}
        metrics['discovery'] = plan.discovery
    passed = formation_floors_pass(metrics, opts.lockstep)
    metrics['passed'] = passed
    with open(os.path.join(run_dir, 'metrics.json'), 'w') as f:
        json.dump(metrics, f, indent=2)
    write_report(run_dir, metrics, formation_floors(opts.lockstep), passed,
                 os.path.join(run_dir, 'formation.yaml'), 'Formation flight (Chapter 4)')
    return metrics, passed


def _add_run_metrics(metrics, run, graph, opts):
    """
    Add what the harness saw of the flight to the report's metrics (in place).

    The nodes' ``/diagnostics`` named by their processes, completion, the bag's end, the
    real-time factor and its target, the start time, the layout, the CPU per node, the
    faults (the harness's, the nodes' own ERROR reports, free-running what a graph slower
    than its clock did) and their effects.

    :param metrics: the report's result (:func:`quad_bringup.reports.formation_report`).
    :param run: :class:`quad_bringup.run_loop.RunResult`.
    :param graph: the graph description.
    :param opts: :class:`FlightOptions`.
    """
    by_ros = {r: s.name for s in graph.nodes for r in s.ros_names()}
    for d in metrics['diagnostics']:
        d['ros_node'], d['node'] = d['node'], by_ros.get(d['node'], d['node'])
    metrics['interrupted'] = run.interrupted
    metrics['completed'] = run.clock_status == 0 and not run.interrupted
    g = metrics['graph']
    if g['t_end_s'] < opts.duration_s - 0.1:
        # (the recorder died, or the clock, or a Ctrl-C): the report covers the bag only
        metrics['bag_ends_s'] = g['t_end_s']
    g.update(real_time_factor=run.real_time_factor, real_time_factor_target=opts.rtf,
             start_to_first_tick_s=run.start_s)
    if opts.rtf_auto is not None:
        g['rtf_auto'] = opts.rtf_auto
    g.update(layout=opts.layout, harness_cpu_pct_of_a_core=run.harness_cpu_pct,
             cpu_pct_of_a_core_by_node={n: round(c, 1) for n, c in run.cpu_pct().items()})
    metrics['faults'] = sorted(run.faults + [
        {'t_s': d['t_s'], 'node': d['node'], 'what': 'diagnostics ERROR: ' + d['what'],
         'source': 'diagnostics'} for d in metrics['diagnostics'] if d['level'] == 'ERROR']
        + collision_faults(metrics, graph)
        + ([] if opts.lockstep else load_faults(metrics, graph)),
        key=lambda f: f['t_s'] if f['t_s'] is not None else -1.0)
    if run.faults:
        metrics['fault_effects'] = fault_effects(run.faults, graph, graph.config['cfg'],
                                                 g['t_end_s'])
    g['lockstep'] = opts.lockstep


def _parser():
    """Return the command line parser of ``formation_flight``."""
    ap = argparse.ArgumentParser(description='Fly the Chapter 4 formation as a node graph.')
    ap.add_argument('--config', default=None, help='formation YAML')
    ap.add_argument('--no-lockstep', action='store_true',
                    help='free-running: the clock paces by wall time (--rtf), nobody waits, '
                    'every node acts on the newest data it has, as on real vehicles')
    ap.add_argument('--respawn', action='store_true',
                    help='start a node that died again with the same parameters (not the '
                    'clock or the recorder)')
    ap.add_argument('--layout', default=None, choices=LAYOUTS,
                    help='one process per node (default) or per agent (simulator, controller '
                    'and estimator in one process, as on one vehicle; the default with '
                    '--no-lockstep)')
    ap.add_argument('--markers', action='store_true',
                    help='run the markers node: /formation/markers (visualization_msgs/'
                    'MarkerArray, for RViz and Foxglove), also kept in the bag')
    ap.add_argument('--view', action='store_true',
                    help='serve the flight live to Foxglove (WebSocket, ws://127.0.0.1:PORT; '
                    'with the markers node)')
    ap.add_argument('--port', type=int, default=8765, help='port of --view (8765)')
    ap.add_argument('--plan', default=None,
                    help='host plan YAML: start only the nodes of --host (README, "Several '
                    'machines"); give every host the same other options')
    ap.add_argument('--host', default=None, help='this host\'s name in --plan')
    ap.add_argument('--max-bag-duration', type=float, default=0.0, metavar='S',
                    help='a new MCAP file of the bag after S seconds of sim time (as ros2 bag '
                    'record; default 0: one file)')
    ap.add_argument('--max-bag-size', type=float, default=0.0, metavar='MB',
                    help='a new MCAP file of the bag past MB megabytes (default 0: one file)')
    add_physics_argument(ap)
    add_vehicle_argument(ap)
    ap.add_argument('--no-figures', action='store_true',
                    help='write metrics.json and report.html without drawing the figures '
                    '(faster; a campaign\'s graph runs)')
    ap.add_argument('--video', action='store_true',
                    help='also render flight.mp4 from the bag (MuJoCo offscreen, EGL or '
                    'OSMesa: Debian libosmesa6), shown in report.html')
    add_run_arguments(ap, 20.0, 1.0, rtf_auto=True)
    return ap


@closes_contexts_last
def main(argv=None):
    """Entry point of ``formation_flight``."""
    a = _parser().parse_args(argv)
    # Ctrl-C (SIGINT) ends the run also when the shell that started it ignores SIGINT (a
    # background job: Python would keep the ignore and the flight would run on)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    if a.max_bag_duration < 0 or a.max_bag_size < 0:
        print('error: --max-bag-duration and --max-bag-size must be >= 0 (0: no limit)',
              file=sys.stderr)
        return 2
    if a.layout is None:
        # free-running, the agent's three nodes share a process as on one vehicle's computer:
        # one process per node missed the command of the period in over half of the periods
        # on a 2-core machine (README, "Time and lock-step")
        a.layout = 'per-agent' if a.no_lockstep else 'per-node'
    try:
        if a.plan is not None and a.host is not None:
            _exec_with_discovery(a)
        if a.rtf == 'auto' and (a.print_graph or a.plan is not None):
            if a.plan is not None:
                raise ConfigError('--rtf auto cannot be used with a host plan (every host must '
                                  'fly the same pace): give a number')
            a.rtf = 1.0         # (the probe runs only when flying)
        if a.print_graph:
            g = _graph_of(a, os.path.join(a.run_dir or 'runs/formation', 'bag'))
            print('\n'.join(g.command_lines()))
            return 0
        auto = None
        if a.rtf == 'auto':
            a.run_dir = a.run_dir or default_run_dir()
            auto = probe_rtf(a.config, a.layout, a.domain_id, a.run_dir)
            a.rtf = auto['rtf']
        print('formation flight: %.0f s of sim time, real-time factor target %s'
              % (a.duration, a.rtf or 'max'), flush=True)
        if a.view:
            print('live view: open ws://127.0.0.1:%d in the Foxglove app (layout: %s)'
                  % (a.port, share_file('quad_bringup', 'config', 'foxglove_layout.json')),
                  flush=True)
        metrics, passed = run_formation_flight(FlightOptions.from_args(a, auto))
    except (ConfigError, StartTimeout) as exc:   # a bad input, or a plan's hosts never came
        print('error: %s' % exc, file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print('interrupted: every node stopped, no report', file=sys.stderr)
        return 130
    return print_summary(metrics, passed, a.rtf)


def print_summary(metrics, passed, rtf):
    """
    Print what a flight ended with and return its exit status.

    :param metrics: :func:`run_formation_flight`'s metrics.
    :param passed: whether the floors held.
    :param rtf: the real-time factor target flown.
    :returns: exit status (130 interrupted, else :func:`exit_status`).
    """
    if 'host' in metrics:           # a host of a plan without the clock
        for f in metrics['faults']:
            print('fault: t=%s s %s %s' % (f['t_s'], f['node'], f['what']))
        print('host %s: the flight ended (clock at t=%.2f s); its nodes stopped; logs in %s'
              % (metrics['host'], metrics['clock_end_s'], metrics['run_dir']))
        return 130 if metrics['interrupted'] else (3 if metrics['faults'] else 0)
    print(format_metrics(metrics))
    if 'hosts' in metrics:
        print('hosts (%s discovery): %s' % (metrics['discovery'], ', '.join(
            '%s@%s' % kv for kv in metrics['hosts'].items())))
    print('floors %s: %s' % (json.dumps(formation_floors(metrics['graph']['lockstep'])),
                             'PASS' if passed else 'FAIL'))
    for f in metrics['faults']:
        print('fault: t=%s s %s %s' % (f['t_s'], f['node'], f['what']))
    for agent, g in metrics.get('ground_hit', {}).items():
        hit = ('reached the ground (z <= %s m) at t=%s s'
               % (metrics['ground_z_m'], g['ground_hit_s'])
               if g['ground_hit_s'] is not None else 'did not reach the ground')
        print('agent %s lost its controller or simulator at t=%s s (z %s m): %s'
              % (agent, g['fault_s'], g['z_at_fault_m'], hit))
    for agent, r in metrics.get('reconverged', {}).items():
        print('agent %s: respawned estimator back at t=%s s (estimate %s m off): %s'
              % (agent, r['back_s'], r['error_at_back_m'],
                 'within 5 cm again from t=%s s' % r['reconverged_s']
                 if r['reconverged_s'] is not None else 'not within 5 cm again'))
    for d in metrics['diagnostics']:
        print('diagnostics: t=%s s %s %s: %s' % (d['t_s'], d['node'], d['level'], d['what']))
    for agent, spans in metrics.get('fault_effects', {}).get('lost_leader_path_s', {}).items():
        print('agent %s had no path from the leader over %s s' % (agent, spans))
    if metrics.get('fault_effects', {}).get('unanchored_from_s') is not None:
        print('estimates unanchored (leader gone) from t=%s s'
              % metrics['fault_effects']['unanchored_from_s'])
    print_load(metrics, rtf)
    if 'bag_ends_s' in metrics:
        print('the bag ends at t=%s s: the report covers the flight up to there'
              % metrics['bag_ends_s'])
    print('run folder: %s' % metrics['run_dir'])
    return 130 if metrics['interrupted'] else exit_status(passed, metrics['faults'])


#: sim seconds of the lock-step probe of ``--rtf auto``
PROBE_S = 2.0
#: the share of the probe's real-time factor that ``--rtf auto`` flies free-running: the
#: probe measures the graph's average throughput, a free-running graph must also absorb its
#: bursts (a graph switch, a collection) within each period (0.7 of the probe still gave a
#: run at 5.03 cm with a second of late periods)
PROBE_MARGIN = 0.5


def probe_rtf(cfg_path, layout, domain_id, run_dir):
    """
    Measure the real-time factor this machine sustains for a formation graph (``--rtf auto``).

    Flies :data:`PROBE_S` of the same graph (formation file, layout) in lock-step as fast as
    it goes, in a free domain of its own, and returns :data:`PROBE_MARGIN` of the real-time
    factor it reached (at most 1, two significant digits): a free-running graph must keep up
    with its clock with room for the machine's jitter.

    :param cfg_path: formation YAML or None.
    :param layout: process layout.
    :param domain_id: the flight's domain (the probe uses another one).
    :param run_dir: the flight's run folder (the probe's logs go to ``probe/`` in it).
    :returns: dict ``probe_rtf`` (measured), ``rtf`` (to fly), ``probe_s``,
        ``probe_domain_id``.
    """
    run_dir = run_dir or tempfile.mkdtemp(prefix='quad-probe-')
    probe_dir = os.path.join(run_dir, 'probe')
    graph = formation_graph(cfg_path, PROBE_S, 0.0, bag_dir=os.path.join(probe_dir, 'bag'),
                            layout=layout)
    cfg = graph.config['cfg']
    exclude = (domain_id,) if isinstance(domain_id, int) else ()
    probe_domain = free_domain(exclude=exclude)
    with Harness(graph, probe_dir, probe_domain,
                 FormationObserver(cfg.n, cfg.offsets), progress=False) as h:
        run = h.run()
    if run.clock_status != 0 or not run.real_time_factor:
        raise ConfigError('--rtf auto: the lock-step probe did not complete (clock status %s, '
                          'logs in %s): give --rtf' % (run.clock_status, probe_dir))
    measured = run.real_time_factor
    rtf = min(1.0, float('%.2g' % (PROBE_MARGIN * measured)))
    print('--rtf auto: a %.0f s lock-step probe of this graph ran at real-time factor %.2f on '
          'this machine: flying at %s (%.0f %% of it)'
          % (PROBE_S, measured, rtf, 100 * PROBE_MARGIN), flush=True)
    return {'probe_rtf': round(measured, 3), 'rtf': rtf, 'probe_s': PROBE_S,
            'probe_domain_id': probe_domain}


def print_load(metrics, rtf):
    """
    Print the late periods of every simulator, and what to do when the graph did not keep up.

    :param metrics: the flight's metrics.
    :param rtf: the real-time factor flown.
    """
    load = metrics['load']
    late = load['late_periods']
    if late and not metrics['graph']['lockstep']:
        print('late periods (flown on a command older than late_command_s): %s' % ', '.join(
            '%s %d/%d' % (n, k, m) for n, k, m in ((n, *v) for n, v in late.items())))
    if load['overloaded']:
        print('the graph could not keep up with its clock at real-time factor %s on this '
              'machine (%s): fly slower, e.g. --rtf auto (a short lock-step probe measures '
              'what this machine sustains)' % (rtf, ', '.join(
                  '%s from t=%s s' % kv for kv in load['overloaded'].items())))


def plan_estimator_params(plan_path):
    """
    Return the estimator parameters a host plan needs (the same on every host).

    With a plan a sender holds a sample longer for a new receiver (``receiver_wait_s``, also
    the leader's), the estimators subscribe to the next graph's in-neighbours ahead of a
    switch, so that the announcement of the subscription has that much longer to arrive, and
    every lock-step wait is longer than that hold (``lockstep_wait_s``, also the simulators'
    and the clock's).

    :param plan_path: host plan file or None.
    :returns: dict or None.
    """
    if plan_path is None:
        return None
    return {'receiver_wait_s': PLAN_RECEIVER_WAIT_S,
            'subscribe_ahead_s': PLAN_SUBSCRIBE_AHEAD_S,
            'lockstep_wait_s': PLAN_LOCKSTEP_WAIT_S}


def _graph_of(a, bag_dir):
    """Return the graph description the command-line options ``a`` ask for."""
    return FlightOptions.from_args(a).graph(bag_dir)


def _exec_with_discovery(a):
    """
    Start this tool again with the plan's discovery set-up, unless it has it already.

    Fast DDS takes its profile (and ``ROS_DISCOVERY_SERVER``) from the environment the process
    started with, not from a change made later: the harness's own participant must be a
    super client of the discovery server like every node.
    """
    if os.environ.get('QUAD_PLAN_DISCOVERY') == a.plan:
        return
    plan = load_plan(a.plan, _graph_of(a, 'bag'))
    env = isolated_env(a.domain_id if isinstance(a.domain_id, int) else 0,
                       profile_dir=os.path.join(tempfile.gettempdir(), 'quad-plan-%s-%d'
                                                % (a.host, os.getpid())),
                       participant_xml=plan.participant_xml())
    env.update(plan.ros_env(), QUAD_PLAN_DISCOVERY=a.plan)
    sys.stdout.flush()
    os.execve(sys.executable, [sys.executable] + sys.argv, env)


def run_host_share(graph, plan, host, run_dir, domain_id, respawn=False):
    """
    Run one host's share of a host plan until the flight ends (the clock's host reports).

    :param graph: the graph description (the same on every host).
    :param plan: HostPlan.
    :param host: this host.
    :param run_dir: this host's folder (``logs/``).
    :param domain_id: ROS domain.
    :param respawn: start a dead node of this host again.
    :returns: dict ``host``, ``nodes``, ``faults``, ``interrupted``, ``clock_end_s``.
    """
    os.makedirs(run_dir, exist_ok=True)
    mine = plan.hosts[host]
    print('host %s: starting %s; the clock runs on host %s'
          % (host, ', '.join(mine) or 'nothing', plan.report_host), flush=True)
    with Harness(graph, run_dir, domain_id, progress=False, respawn=respawn, plan=plan,
                 host=host) as h:
        run = h.run_host()
    return {'host': host, 'nodes': mine, 'faults': run.faults, 'interrupted': run.interrupted,
            'clock_end_s': round(run.sim_s, 3), 'run_dir': run_dir}


def fault_effects(faults, graph, cfg, t_end_s):
    """
    Return what the deaths meant for the formation.

    ``lost_leader_path_s``: agent -> intervals [t0, t1] (s) in which it had no directed path
    from the leader, once dead (or hung to the end) estimators and a dead leader stop relaying
    (:func:`quad_topology.graphs.cut_off_intervals`); ``unanchored_from_s``: when the leader
    died (the estimates follow their neighbours only from then on), or None.

    :param faults: the run's faults (:class:`quad_bringup.run_loop.RunResult`).
    :param graph: the graph description.
    :param cfg: formation config.
    :param t_end_s: end of the report (s).
    :returns: dict.
    """
    gone, hung = {}, {}
    for f in faults:
        if f['what'].startswith('stopped'):
            hung[f['node']] = f
        elif f['what'].startswith('continued'):
            hung.pop(f['node'], None)
    for f in faults + list(hung.values()):
        # a death, or a hang that never ended: its nodes relay nothing from then on
        if not (f['what'].startswith(('killed', 'exited')) or f in hung.values()):
            continue
        s = graph.node(f['node'])
        t = f['t_s'] if f['t_s'] is not None else 0.0
        if s.role == 'leader':
            gone.setdefault(0, t)
        elif s.role in ('estimator', 'agent') and s.agent:
            gone.setdefault(s.agent, t)
    lost = cut_off_intervals(cfg.graphs, cfg.period_s, gone, t_end_s)
    return {'lost_leader_path_s': {str(i): v for i, v in sorted(lost.items())},
            'unanchored_from_s': gone.get(0)}


def _agents_with(faults, graph, what, roles, first=True):
    """Return agent -> sim time (s) of the faults of ``roles`` whose text starts ``what``."""
    out = {}
    for f in faults:
        if not f['what'].startswith(what):
            continue
        s = graph.node(f['node'])
        if s.agent and s.role in roles and (not first or s.agent not in out):
            out[s.agent] = f['t_s'] if f['t_s'] is not None else 0.0
    return out


def collision_faults(metrics, graph):
    """
    Return a fault per pair of vehicles that collided (their spheres met, in the bag).

    :param metrics: :func:`quad_bringup.reports.formation_report`'s result (``collisions``).
    :param graph: the graph description.
    :returns: list of fault dicts (``source`` ``collision``, on the first one's simulator).
    """
    sims = {s.agent: s.name for s in graph.nodes if s.role in ('sim', 'agent')}
    return [{'t_s': c['t_s'], 'node': sims.get(c['agents'][0], 'agent%d' % c['agents'][0]),
             'what': 'collision of agents %d and %d (%.3f m apart, collision radius %g m)'
             % (c['agents'][0], c['agents'][1], c['separation_m'],
                metrics['collision_radius_m']), 'source': 'collision'}
            for c in metrics.get('collisions', [])]


def load_faults(metrics, graph):
    """
    Return the faults of a free-running flight that its nodes report only as WARN or not at all.

    A failsafe that took over (no fresh command within ``command_timeout_s``) and a vehicle
    that reached the ground without a known death (:func:`vehicles_left` covers those).

    :param metrics: :func:`quad_bringup.reports.formation_report`'s result (``load``,
        ``diagnostics`` with process names).
    :param graph: the graph description.
    :returns: list of fault dicts (``source`` ``load``).
    """
    load = metrics['load']
    by_ros = {r: s.name for s in graph.nodes for r in s.ros_names()}
    out = [{'t_s': f['t_s'], 'node': by_ros.get(f['node'], f['node']), 'what': f['what'],
            'source': 'load'} for f in load['failsafe']]
    sims = {s.agent: s.name for s in graph.nodes if s.role in ('sim', 'agent')}
    for agent, t in load['ground_hit_s'].items():
        out.append({'t_s': t, 'node': sims.get(int(agent), 'agent%s' % agent),
                    'what': 'reached the ground (z <= %s m)' % metrics['ground_z_m'],
                    'source': 'load'})
    return out


def vehicles_left(faults, graph):
    """
    Return the agents whose controller or simulator died, with when (sim s).

    :param faults: the run's faults.
    :param graph: the graph description.
    :returns: dict agent -> t (s).
    """
    return _agents_with(faults, graph, ('killed', 'exited'), ('controller', 'sim', 'agent'))


def estimators_back(faults, graph):
    """
    Return the agents whose respawned estimator published again, with when (sim s, last).

    :param faults: the run's faults.
    :param graph: the graph description.
    :returns: dict agent -> t (s).
    """
    return _agents_with(faults, graph, 'back', ('estimator', 'agent'), first=False)


def exit_status(passed, faults):
    """
    Return a flight's exit status: 0 completed and floors met, 1 floors not met, 3 faults.

    (2 is a bad configuration or input, returned before anything flies.)

    :param passed: floors met.
    :param faults: the run's faults.
    :returns: int.
    """
    if faults:
        return 3
    return 0 if passed else 1


if __name__ == '__main__':
    sys.exit(main())

"""
Scaling benchmark: ``scripts/benchmark.sh --scaling`` (a table, never a test).

For each number of agents N (default 1, 2, 5, 8, 12, 16) it generates a formation file
(:func:`scaling_config`: the default file's gains and vehicle, offsets on a regular polygon of
radius 1.5 m, two switching digraphs that are trees rooted at the leader, so the leader reaches
everyone in each) and, for each process layout, flies:

* the formation graph (lock-step, clock at full speed, recorder on);
* the same graph with every simulator, controller and estimator replaced by a relay
  (:mod:`quad_bench.relay`): same topics, types, rates, subscriptions and lock-step waits, no
  computation: the cost of the graph's message pattern on this machine;
* at 5 agents one process per node, the relays frozen at the pattern of 2026-12-18 (72
  deliveries per tick), the fixed yardstick (``frozen``);

and the offline lock-step runner on the same file. Per run: real-time factor, CPU per node
kind (percent of one core), message deliveries per second of wall time (each message counted
once per matched subscription), DDS participants (one per process in Jazzy, the harness
included) and wall time to discovery (start of the processes to the first tick). Prints the
table, writes ``benchmark.json`` and ``scaling.png`` in ``--out``.

One pair of flights moves by more than the floors' margins on a machine whose speed drifts
(the 16-agent relay flew 0.30 and 0.44 ten minutes apart, 2026-12-24): ``--repeat K`` flies
K interleaved rounds per size and layout, every other one in reverse order, and adds the
median of the rounds' graph / relay (:func:`run_scaling`).
"""

import argparse
import json
import math
import os
import time

import numpy as np
import yaml

from quad_analysis.formation_report import read_bag
from quad_core import names
from quad_offline.lockstep import run_formation
from quad_recorder.bag import bag_topics
from quad_bringup.domains import closes_contexts_last
from quad_bringup.graph import LAYOUTS, NodeSpec, formation_graph
from quad_bringup.harness import Harness
from quad_bringup.observers import FormationObserver
from quad_bringup.scenario import default_formation_file, formation_config

DEFAULT_AGENTS = (1, 2, 5, 8, 12, 16)


def tree_graphs(n):
    """
    Return two n x (n + 1) adjacency matrices (column 0 the leader): binary trees at the leader.

    The first has parent(i) = i // 2 (agent 1 hears the leader); the second is the same tree
    over the agents in reverse order (agent n hears the leader).

    :param n: number of agents.
    :returns: list of two nested lists.
    """
    g1 = [[0] * (n + 1) for _ in range(n)]
    g2 = [[0] * (n + 1) for _ in range(n)]
    for i in range(1, n + 1):
        g1[i - 1][i // 2] = 1
        r = n + 1 - i                    # reversed numbering: node r plays i
        parent = i // 2
        g2[r - 1][0 if parent == 0 else n + 1 - parent] = 1
    return [g1, g2]


def scaling_config(n, path, base=None):
    """
    Write an n-agent formation file derived from the default one.

    :param n: number of agents.
    :param path: output YAML.
    :param base: formation file to start from (default: the installed one).
    :returns: path.
    """
    with open(base or default_formation_file()) as f:
        doc = yaml.safe_load(f)
    p0 = doc['agents']['initial_position_m']
    psi0 = doc['agents']['initial_yaw_rad']
    e0 = doc['initial_estimates']['position_m']
    epsi = doc['initial_estimates']['yaw_rad']
    k = len(p0)
    doc['n'] = n
    doc['graphs'] = tree_graphs(n)
    doc['agents']['offsets_m'] = [[round(1.5 * math.cos(2 * math.pi * i / n), 4),
                                   round(1.5 * math.sin(2 * math.pi * i / n), 4), 0.0]
                                  for i in range(n)]
    doc['agents']['initial_position_m'] = [[p0[i % k][0], p0[i % k][1],
                                            p0[i % k][2] + 0.1 * (i // k)] for i in range(n)]
    doc['agents']['initial_yaw_rad'] = [psi0[i % k] for i in range(n)]
    doc['initial_estimates']['position_m'] = [e0[i % k] for i in range(n)]
    doc['initial_estimates']['yaw_rad'] = [epsi[i % k] for i in range(n)]
    with open(path, 'w') as f:
        yaml.safe_dump(doc, f, default_flow_style=None, sort_keys=False)
    return path


def relay_graph(graph, pattern='graph'):
    """
    Return the graph with every simulator, controller and estimator replaced by a relay.

    :param graph: a formation GraphSpec.
    :param pattern: whose message pattern the relays reproduce, one of
        :data:`quad_bench.relay.PATTERNS`.
    :returns: GraphSpec (the same object, modified).
    """
    cfg = graph.config['cfg']
    first = cfg.graphs[0]

    def relay(spec):
        mode = {'sim_node': 'sim', 'controller_node': 'controller',
                'estimator_node': 'estimator'}[spec.executable]
        params = {'mode': mode, 'rate_hz': float(cfg.estimator_rate_hz), 'pattern': pattern,
                  'agent_id': spec.agent or 1}
        if mode == 'estimator':
            i = spec.agent
            params['neighbours'] = [j for j in range(cfg.n + 1) if first[i - 1][j] > 0]
            params.update(subscribe_ahead_s=spec.params['subscribe_ahead_s'],
                          information=spec.params.get('information', 'thesis'))
        # (under the name of the node it stands in for: the leader's and the estimators'
        # first samples wait for /quadN/estimator_node, the recorder's for the simulators)
        return NodeSpec(spec.name, 'quad_bench', 'bench_agent_relay', role=spec.role,
                        namespace=spec.namespace, agent=spec.agent, params=params,
                        remaps=dict(spec.remaps, __node=spec.ros_names()[0].rsplit('/', 1)[1]))
    for spec in graph.nodes:
        if spec.members:
            spec.members = [relay(m) for m in spec.members]
    graph.nodes = [relay(s) if s.executable in ('sim_node', 'controller_node',
                                                'estimator_node') else s
                   for s in graph.nodes]
    return graph


def deliveries_per_sim_s(subs, counts, duration_s, rate_hz, progress_period_s, clock_hz=None):
    """
    Return the messages delivered per second of sim time: per topic, its rate x subscribers.

    :param subs: topic -> subscriber count (averaged over the flight).
    :param counts: topic -> messages in the bag (the recorded topics' rates).
    :param duration_s: sim seconds flown.
    :param rate_hz: the control rate (the recorder's acknowledgement, not recorded, runs at
        it).
    :param progress_period_s: the snapshots' period (sim s).
    :param clock_hz: the ``/clock`` tick rate (not recorded; default ``rate_hz``).
    :returns: float.
    """
    total = 0.0
    for topic, n_subs in subs.items():
        if topic in counts:
            r = counts[topic] / duration_s
        elif topic == names.CLOCK:
            r = rate_hz if clock_hz is None else clock_hz
        elif topic == names.RECORDER_ACK:
            r = rate_hz
        elif topic.startswith(names.SNAPSHOT_PREFIX):
            r = 1.0 / progress_period_s
        else:
            r = 0.0
        total += r * n_subs
    return total


#: each topic's subscribers are counted every this much sim time (s) from
#: :data:`SUBSCRIBERS_FROM_S` on, and averaged: estimators hold the next graph's subscriptions
#: for a part of each period, so one count would depend on when it was taken
SUBSCRIBERS_EVERY_S = 0.1
SUBSCRIBERS_FROM_S = 1.0


def fly(graph, run_dir, domain_id, timeout_s=900.0, offline=None):
    """
    Run a formation graph and measure it.

    :param graph: GraphSpec (with a recorder).
    :param run_dir: run folder.
    :param domain_id: ROS domain.
    :param timeout_s: longest wall time of the flight.
    :param offline: the offline run of the same file (:func:`run_formation`), to compare the
        recorded positions with (None: no comparison).
    :returns: dict of figures.
    """
    cfg = graph.config['cfg']
    obs = FormationObserver(cfg.n, cfg.offsets)
    seen = {}
    first_tick = []
    t0 = time.monotonic()
    next_ns = [SUBSCRIBERS_FROM_S * 1e9]

    def on_spin(h):
        if not first_tick and obs.t_ns is not None:
            first_tick.append(time.monotonic() - t0)
        if (obs.t_ns or 0) >= next_ns[0]:
            next_ns[0] = obs.t_ns + SUBSCRIBERS_EVERY_S * 1e9
            for topic, _ in h.node.get_topic_names_and_types():
                seen.setdefault(topic, []).append(h.node.count_subscribers(topic))
    with Harness(graph, run_dir, domain_id, obs, progress=False) as h:
        run = h.run(timeout_s=timeout_s, on_spin=on_spin)
    subs = {topic: sum(n) / len(n) for topic, n in seen.items()}
    rate = float(cfg.estimator_rate_hz)
    clock = next(s for s in graph.nodes if s.role == 'clock')
    per_sim_s = deliveries_per_sim_s(subs, bag_topics(os.path.join(run_dir, 'bag')),
                                     graph.duration_s, rate, obs.progress_period_s,
                                     clock.params.get('rate_hz', rate))
    kinds = {}
    cpu = run.cpu_pct()
    for spec in graph.nodes:
        kinds.setdefault(spec.role, 0.0)
        kinds[spec.role] += cpu.get(spec.name, 0.0)
    kinds['harness'] = run.harness_cpu_pct or 0.0
    diff = error = None
    if offline is not None:
        try:
            log = read_bag(os.path.join(run_dir, 'bag'), cfg.n)
        except ValueError as e:     # (a flight that left no complete instant: its row says
            error = str(e)          # so, and the benchmark goes on)
        else:
            idx = np.searchsorted(offline['t'], log['t'] - 1e-9)
            diff = float(np.abs(offline['p'][idx] - log['p']).max())
    return {'max_graph_vs_offline_position_m': diff, 'error': error, 'subscriptions': subs,
            'real_time_factor': run.real_time_factor, 'wall_s': run.wall_s,
            'completed': run.clock_status == 0 and not run.faults,
            'faults': [f['what'] for f in run.faults or []],
            'cpu_pct_by_kind': {k: round(v, 1) for k, v in kinds.items()},
            'cpu_pct_total': round(sum(kinds.values()), 1),
            'deliveries_per_tick': round(per_sim_s / rate, 1),
            'deliveries_per_wall_s': round(per_sim_s * run.real_time_factor, 0),
            'dds_participants': len(graph.nodes) + 1,
            'discovery_wall_s': round(first_tick[0], 2) if first_tick else None}


def run_scaling(agents, layouts, duration_s, out, domain_id, relay=True, repeat=1):
    """
    Run the whole benchmark; return the result rows.

    With ``repeat`` above 1, each size and layout flies ``repeat`` rounds of its kinds (graph,
    relay, frozen), every other round in the reverse order (graph, relay, frozen, then frozen,
    relay, graph: a drift of the machine's speed during the rounds weighs on both sides alike),
    each round's graph / relay from that round's flights, and after the rounds one summary row
    per kind (``round: 'median'``): the median real-time factor and the median of the rounds'
    ratios (:func:`median_rows`).

    :param agents: numbers of agents.
    :param layouts: process layouts.
    :param duration_s: sim seconds of each flight.
    :param out: output folder.
    :param domain_id: ROS domain (each run uses it in turn).
    :param relay: also fly the relay stand-ins.
    :param repeat: rounds per size and layout (>= 1).
    :returns: list of dicts.
    """
    if repeat < 1:
        raise ValueError('repeat must be at least 1 (got %r)' % (repeat,))
    rows = []
    os.makedirs(out, exist_ok=True)
    for n in agents:
        path = scaling_config(n, os.path.join(out, 'formation_%d.yaml' % n))
        cfg = formation_config(path)
        t = time.perf_counter()
        offline = run_formation(cfg, duration_s)
        rows.append({'agents': n, 'kind': 'offline', 'layout': '-',
                     'real_time_factor': duration_s / (time.perf_counter() - t)})
        print(_line(rows[-1]), flush=True)
        for layout in layouts:
            kinds = _kinds(n, layout, relay)
            flown = []
            for k in range(repeat):
                got = {}
                for kind in kinds if k % 2 == 0 else kinds[::-1]:
                    run_dir = os.path.join(out, '%s-%s-%d%s' % (
                        kind, layout, n, '' if repeat == 1 else '-r%d' % (k + 1)))
                    # (the frozen yardstick keeps its clock of 2026-12-18: a tick per period)
                    graph = formation_graph(path, duration_s, 0.0,
                                            bag_dir=os.path.join(run_dir, 'bag'),
                                            layout=layout,
                                            periods_per_tick=1 if kind == FROZEN_KIND else None)
                    if kind != 'graph':
                        relay_graph(graph, 'frozen' if kind == FROZEN_KIND else 'graph')
                    row = {'agents': n, 'kind': kind, 'layout': layout, 'round': k + 1}
                    row.update(fly(graph, run_dir, domain_id,
                                   offline=offline if kind == 'graph' else None))
                    got[kind] = row
                    # a row is printed once its ratio is known: a stand-in flown before the
                    # round's graph (a reversed round) is printed with the graph
                    if kind == 'graph':
                        ready = list(got)
                    else:
                        ready = [kind] if 'graph' in got else []
                    for done in ready:
                        if done != 'graph':
                            got[done]['graph_over_relay'] = graph_over_relay(got['graph'],
                                                                             got[done])
                        print(_line(got[done]), flush=True)
                flown.extend(got[kind] for kind in kinds)
            rows.extend(flown)
            if repeat > 1:
                for row in median_rows(flown):
                    rows.append(row)
                    print(_median_line(row), flush=True)
    return rows


def median_rows(flown):
    """
    Return one summary row per kind of the rounds ``flown`` (one size and layout).

    :param flown: the flights' rows (``kind``, ``round``, ``real_time_factor``,
        ``graph_over_relay`` for a stand-in).
    :returns: list of dicts with ``round: 'median'``, the median ``real_time_factor`` of the
        kind's completed flights, ``graph_over_relay`` the median of the rounds' ratios (None
        when no round has one), ``ratios`` every round's ratio and ``rounds`` their number.
    """
    out = []
    for kind in dict.fromkeys(r['kind'] for r in flown):
        mine = [r for r in flown if r['kind'] == kind]
        rtf = [r['real_time_factor'] for r in mine if r.get('completed')]
        ratios = [r.get('graph_over_relay') for r in mine]
        known = [x for x in ratios if x is not None]
        out.append({'agents': mine[0]['agents'], 'kind': kind, 'layout': mine[0]['layout'],
                    'round': 'median', 'rounds': len(mine),
                    'completed_rounds': len(rtf),
                    'real_time_factor': float(np.median(rtf)) if rtf else None,
                    'ratios': ratios if kind != 'graph' else None,
                    'graph_over_relay': (round(float(np.median(known)), 3) if known else None)
                    if kind != 'graph' else None})
    return out


def _median_line(r):
    rtf = r['real_time_factor']
    ratio = r['graph_over_relay']
    return '%-3d %-8s %-9s %6s %5s  median of %d rounds (%d complete)%s' % (
        r['agents'], r['kind'], r['layout'], '-' if rtf is None else '%.2f' % rtf,
        '-' if ratio is None else '%.2f' % ratio, r['rounds'], r['completed_rounds'],
        '' if r['ratios'] is None else '; g/r of each: ' + ', '.join(
            '-' if x is None else '%.2f' % x for x in r['ratios']))


#: the row of the relays frozen at the graph's message pattern of 2026-12-18 (72 deliveries
#: per tick at 5 agents one process per node), the fixed yardstick of the graph's speed:
#: flown for these numbers of agents, in the per-node layout
FROZEN_KIND = 'frozen'
FROZEN_AGENTS = (5,)


def _kinds(n, layout, relay):
    """Return the kinds of flight of ``n`` agents in ``layout``: graph, relay, frozen."""
    if not relay:
        return ('graph',)
    if n in FROZEN_AGENTS and layout == 'per-node':
        return ('graph', 'relay', FROZEN_KIND)
    return ('graph', 'relay')


HEADER = ('%-3s %-8s %-9s %6s %5s %7s %6s %7s %5s %6s %8s  %s'
          % ('N', 'kind', 'layout', 'RTF', 'g/r', 'CPU%', 'msg/t', 'msg/s', 'DDS', 'disc',
             '=offl m', 'CPU % by kind'))


def graph_over_relay(graph_row, relay_row):
    """
    Return the graph's real-time factor over its relay stand-ins' (same size and layout).

    :param graph_row: the graph's row.
    :param relay_row: the relay's row.
    :returns: float, or None when either did not complete.
    """
    g, r = graph_row.get('real_time_factor'), relay_row.get('real_time_factor')
    if not g or not r or not graph_row.get('completed') or not relay_row.get('completed'):
        return None
    return round(g / r, 3)


def _line(r):
    if r['kind'] == 'offline':
        return '%-3d %-8s %-9s %6.2f' % (r['agents'], r['kind'], r['layout'],
                                         r['real_time_factor'])
    diff = r['max_graph_vs_offline_position_m']
    ratio = r.get('graph_over_relay')
    return '%-3d %-8s %-9s %6.2f %5s %7.0f %6.0f %7.0f %5d %6s %8s  %s' % (
        r['agents'], r['kind'], r['layout'], r['real_time_factor'],
        '-' if ratio is None else '%.2f' % ratio, r['cpu_pct_total'],
        r['deliveries_per_tick'], r['deliveries_per_wall_s'], r['dds_participants'],
        '%.1f' % r['discovery_wall_s'] if r['discovery_wall_s'] is not None else '-',
        ('incomplete' if r.get('error') else 'FAULT' if r.get('faults') else '-')
        if diff is None else '%.2g' % diff,
        ' '.join('%s %.0f' % kv for kv in sorted(r['cpu_pct_by_kind'].items())))


def plot(rows, path):
    """
    Write the real-time factor and deliveries per second over N.

    :param rows: result rows.
    :param path: PNG path.
    """
    from quad_analysis.plotting import plt
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    # (with rounds: the flights of the first round; the medians have no message counts)
    rows = [r for r in rows if r.get('round', 1) == 1]
    keys = sorted({(r['kind'], r['layout']) for r in rows})
    for n, (kind, layout) in enumerate(keys):
        color = 'C%d' % n       # one colour per series in both panels
        sel = sorted((r for r in rows if (r['kind'], r['layout']) == (kind, layout)),
                     key=lambda r: r['agents'])
        label = kind if kind == 'offline' else '%s, %s' % (kind, layout)
        a1.plot([r['agents'] for r in sel], [r['real_time_factor'] for r in sel], 'o-',
                color=color, label=label)
        if kind != 'offline':
            a2.plot([r['agents'] for r in sel], [r['deliveries_per_wall_s'] for r in sel],
                    'o-', color=color, label=label)
    a1.axhline(1.0, color='k', lw=0.8, ls=':')
    a1.set_yscale('log')
    a1.set_xlabel('agents')
    a1.set_ylabel('real-time factor (lock-step, clock at full speed)')
    a2.set_xlabel('agents')
    a2.set_ylabel('message deliveries per wall second')
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


@closes_contexts_last
def main(argv=None):
    """Entry point of ``benchmark --scaling``."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    ap.add_argument('--scaling', action='store_true')
    ap.add_argument('--agents', default=','.join(str(n) for n in DEFAULT_AGENTS),
                    help='comma-separated numbers of agents')
    ap.add_argument('--layouts', default=','.join(LAYOUTS))
    ap.add_argument('--duration', type=float, default=10.0, help='sim seconds per flight')
    ap.add_argument('--no-relay', action='store_true', help='skip the relay stand-ins')
    ap.add_argument('--repeat', type=int, default=1,
                    help='rounds per size and layout, interleaved; g/r: the median of the '
                    "rounds' ratios")
    ap.add_argument('--domain-id', type=int, default=77)
    ap.add_argument('--out', default=None,
                    help='output folder (default runs/benchmark-<time>)')
    a = ap.parse_args(argv)
    out = a.out or os.path.join('runs', 'benchmark-' + time.strftime('%Y%m%d-%H%M%S'))
    agents = [int(x) for x in a.agents.split(',') if x]
    layouts = [x for x in a.layouts.split(',') if x]
    if a.repeat < 1:
        ap.error('--repeat must be at least 1')
    print('scaling benchmark: %s agents, layouts %s, %.0f s of sim time each%s; %s, %d cores'
          % (agents, layouts, a.duration,
             '' if a.repeat == 1 else ', %d interleaved rounds' % a.repeat,
             time.strftime('%Y-%m-%d'), os.cpu_count()))
    print(HEADER)
    rows = run_scaling(agents, layouts, a.duration, out, a.domain_id, relay=not a.no_relay,
                       repeat=a.repeat)
    meta = {'date': time.strftime('%Y-%m-%d %H:%M'), 'cpus': os.cpu_count(),
            'machine': ' '.join(os.uname()), 'duration_s': a.duration, 'repeat': a.repeat}
    with open(os.path.join(out, 'benchmark.json'), 'w') as f:
        json.dump({'meta': meta, 'rows': rows}, f, indent=2)
    plot(rows, os.path.join(out, 'scaling.png'))
    print('\n' + HEADER)
    for r in rows:
        print(_median_line(r) if r.get('round') == 'median' else _line(r))
    print('written: %s, %s' % (os.path.join(out, 'benchmark.json'),
                               os.path.join(out, 'scaling.png')))
    return 0

"""
``scripts/run_ground.sh`` and ``scripts/run_agent.sh N``: the formation one terminal at a time.

Six separate ``formation_flight`` processes (the ground and five agents, started in that
order a moment apart, as a user would), each starting its own nodes; the ground's report must
equal the offline run, and every agent terminal ends by itself when the flight ends.
"""

import json
import os
import signal
import subprocess
import time

import pytest

from quad_bringup.procs import executable_path, isolated_env

pytestmark = pytest.mark.integration

#: longest wait for an agent terminal once the ground's has ended (wall s): it ends on the
#: ground's word, or 10 s after the ground's clock and harness left
# how long the test waits for an agent terminal to end after the ground's (on a loaded machine
# one took over 30 s to see /harness/done and stop its nodes)
HOST_END_S = 90


def test_ground_and_five_agent_terminals_fly_the_offline_run(domain_id, tmp_path):
    """
    Six terminals (ground and one per agent) fly the offline run.

    Slow: six formation_flight processes, each with its own harness and nodes, that find each
    other before a 4 s flight, and the report.
    """
    exe = executable_path('quad_bringup', 'formation_flight')
    common = ['--plan', 'terminals', '--duration', '4', '--rtf', '0',
              '--domain-id', str(domain_id)]
    env = isolated_env(domain_id)
    procs = {}
    try:
        for host in ['ground'] + ['agent%d' % k for k in range(1, 6)]:
            procs[host] = subprocess.Popen(
                [exe, '--host', host, '--run-dir', str(tmp_path / host)] + common, env=env,
                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                start_new_session=True)
            time.sleep(0.5)
        outs = {}
        try:
            # the ground first: an agent terminal ends once the ground's flight has ended
            outs['ground'] = procs['ground'].communicate(timeout=240)[0]
            for h, p in procs.items():
                outs[h] = outs.get(h) or p.communicate(timeout=HOST_END_S)[0]
        except subprocess.TimeoutExpired:
            for p in procs.values():
                if p.poll() is None:
                    os.killpg(p.pid, signal.SIGKILL)
            outs = {h: outs.get(h) or p.communicate()[0] for h, p in procs.items()}
            pytest.fail('a terminal did not end:\n' + '\n'.join(
                '--- %s (exit %s)\n%s' % (h, procs[h].returncode, o[-1500:])
                for h, o in outs.items()))
    finally:
        for p in procs.values():
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
    for k in range(1, 6):
        out = outs['agent%d' % k]
        assert procs['agent%d' % k].returncode == 0, out[-2000:]
        assert 'host agent%d: starting sim%d, controller%d, estimator%d' % (k, k, k, k) in out
        assert 'the flight ended (clock at t=4.00 s)' in out
        assert 'has been gone for' not in out      # it ended on the ground's word
    m = json.loads((tmp_path / 'ground' / 'metrics.json').read_text())
    assert m['max_graph_vs_offline_position_m'] == 0.0, outs['ground'][-3000:]
    assert m['max_graph_vs_offline_estimate_m'] == 0.0
    assert m['hosts']['estimator5'] == 'agent5' and m['discovery'] == 'localhost'
    assert m['graph']['t_end_s'] == pytest.approx(4.0)

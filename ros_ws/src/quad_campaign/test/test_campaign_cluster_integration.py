"""
A campaign on a real Dask cluster: a scheduler and two workers, each its own process.

The campaign goes through ``campaign --scheduler`` (as a user runs it); one worker is killed
(SIGKILL, with its nanny) in the middle; the table equals the local cluster's byte for byte,
every run once. Everything runs on loopback; every process the test starts is ended by its
PID (SIGTERM, then SIGKILL after 10 s), also on failure, and the semaphores the killed ones
leave in ``/dev/shm`` are removed.
"""

import os
import signal
import socket
import subprocess
import sys
import textwrap
import time

import pytest

from quad_bringup import shm
from quad_bringup.procs import executable_path
from quad_campaign import table
from quad_campaign.cli import run_campaign

pytestmark = pytest.mark.integration

CAMPAIGN = '''
name: cluster
seed: 11
repeat: 6
axes: [{name: depths, generator: digraph_pair}]
metrics: [formation_rms_m, settle_s, max_depth]
'''


def _free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def _dask(*args, log):
    return subprocess.Popen([os.path.join(os.path.dirname(sys.executable), 'dask')]
                            + list(args), stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)


def _end(procs):
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGTERM)
    deadline = time.monotonic() + 10
    for p in procs:
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=30)


def _semaphores():
    """Return the Python multiprocessing semaphores in /dev/shm (``sem.mp-*``)."""
    return {n for n in os.listdir(shm.SHM_DIR) if n.startswith('sem.mp-')}


def _remove_semaphores_left(before):
    """Remove the semaphores made since ``before`` that no live process holds (the killed)."""
    used = shm.in_use()
    for name in _semaphores() - before:
        path = os.path.join(shm.SHM_DIR, name)
        if path not in used:
            os.unlink(path)


def test_a_campaign_on_a_scheduler_with_a_worker_killed_equals_the_local_run(tmp_path):
    """
    Six 20 s offline formation runs locally, then on a scheduler losing a worker.

    Slow: twelve offline formation flights (two workers each time), the cluster's start.
    """
    path = tmp_path / 'cluster.yaml'
    path.write_text(textwrap.dedent(CAMPAIGN))
    local, _ = run_campaign(str(path), str(tmp_path / 'local'), workers=2, progress=False)
    address = 'tcp://127.0.0.1:%d' % _free_port()
    log = open(tmp_path / 'dask.log', 'w')
    procs = []
    semaphores = _semaphores()
    try:
        procs.append(_dask('scheduler', '--host', '127.0.0.1', '--port',
                           address.rsplit(':', 1)[1], '--no-dashboard', log=log))
        time.sleep(2.0)
        for _ in range(2):
            procs.append(_dask('worker', address, '--nthreads', '1', '--no-dashboard',
                               '--memory-limit', '0', log=log))
        out = tmp_path / 'remote'
        cli = subprocess.Popen([executable_path('quad_campaign', 'campaign'), str(path),
                                '--scheduler', address, '--out', str(out)],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               start_new_session=True)
        procs.append(cli)
        cache = out / 'cache'
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and cli.poll() is None and not (
                cache.is_dir() and len([f for f in os.listdir(cache)
                                        if f.endswith('.json')]) >= 2):
            time.sleep(0.1)
        assert cli.poll() is None, cli.stdout.read()
        os.killpg(procs[1].pid, signal.SIGKILL)     # a worker (and its nanny) gone mid-run
        text = cli.communicate(timeout=300)[0]
        assert cli.returncode == 0, text
    finally:
        _end(procs)
        log.close()
        # (a process killed by SIGKILL removes none of its semaphores)
        _remove_semaphores_left(semaphores)
    remote = table.read(str(out / 'results.parquet'))
    assert [r['run'] for r in remote] == list(range(6))         # none lost, none twice
    assert remote == local
    assert (out / 'results.parquet').read_bytes() == \
        (tmp_path / 'local' / 'results.parquet').read_bytes()
    assert len(os.listdir(cache)) == 6

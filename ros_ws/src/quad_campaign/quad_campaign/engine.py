"""
A campaign's runs on Dask distributed: a local cluster, or any scheduler by address.

Every run is cached under ``cache/<key>.json`` in the campaign's folder, the key a hash of
what it flies and of the code (:meth:`quad_campaign.campaign.Run.key`): an interrupted
campaign run again with ``resume`` computes only the runs it did not finish. At most
:data:`IN_FLIGHT_PER_WORKER` runs per worker are in flight, the next submitted as one
finishes. Results stream into the cache as they come; the table is made from the cache in
run order, so it is the same whichever cluster (and in whatever order) ran them.
"""

import json
import os
import sys
import time

from .runners import code_version, execute


def _cache_path(out_dir, key):
    return os.path.join(out_dir, 'cache', key + '.json')


def cached(out_dir, key):
    """
    Return a run's cached result, or None.

    :param out_dir: the campaign's folder.
    :param key: the run's key.
    :returns: dict or None.
    """
    try:
        with open(_cache_path(out_dir, key)) as f:
            return json.load(f)
    except (OSError, ValueError):       # (missing, or cut short by a kill: run it again)
        return None


def _store(out_dir, key, result):
    path = _cache_path(out_dir, key)
    tmp = path + '.tmp'
    with open(tmp, 'w') as f:
        json.dump(result, f)
    os.replace(tmp, path)               # whole or absent, also if the driver is killed


def make_client(scheduler=None, workers=None):
    """
    Return a Dask client: of the scheduler at ``scheduler``, or of a new local cluster.

    The local cluster has one single-threaded worker process per core (``workers``), no
    dashboard, and the driver's environment (the workspace on the Python path).

    :param scheduler: ``tcp://HOST:PORT`` or None.
    :param workers: worker processes of the local cluster (default: the machine's cores).
    :returns: (Client, the LocalCluster or None).
    """
    from dask.distributed import Client, LocalCluster
    if scheduler:
        return Client(scheduler), None
    cluster = LocalCluster(n_workers=workers or os.cpu_count(), threads_per_worker=1,
                           processes=True, dashboard_address=None, memory_limit=0)
    return Client(cluster), cluster


#: runs in flight per worker thread of the cluster (submitted ahead, so no worker waits)
IN_FLIGHT_PER_WORKER = 4


def _workers(client):
    """Return the cluster's worker threads now (at least 1)."""
    return max(1, sum(client.nthreads().values()))


def run_dir(out_dir, index):
    """
    Return the folder a run may keep its files in (a plugin runner's: the fault matrix's bags).

    :param out_dir: the campaign's folder.
    :param index: the run's index.
    :returns: str (absolute).
    """
    return os.path.abspath(os.path.join(out_dir, 'runs', 'run-%d' % index))


def run_runs(runs, out_dir, scheduler=None, workers=None, progress=True, total=None,
             runner=None):
    """
    Run every run not in the cache yet; return every run's result, in run order.

    ``runs`` may be an iterator (:func:`quad_campaign.campaign.iter_runs`): a run is made only
    when the window has room for it, and the driver keeps of each finished run only what the
    table holds (its index, axis values and result), not its document.

    :param runs: iterable of :class:`quad_campaign.campaign.Run`, in index order.
    :param out_dir: the campaign's folder (``cache/`` made in it).
    :param scheduler: a Dask scheduler's address, or None for a local cluster.
    :param workers: worker processes of the local cluster.
    :param progress: print a progress bar (stderr).
    :param total: how many runs there are (for the bar; default ``len(runs)``).
    :param runner: the campaign's runner (its code version: a plugin's package counts).
    :returns: list of dicts (:func:`quad_campaign.runners.execute`'s, with ``key``, ``run``
        (the index) and ``values`` added).
    """
    os.makedirs(os.path.join(out_dir, 'cache'), exist_ok=True)
    code = code_version(runner)
    out = []
    bar = _Progress(len(runs) if total is None else total, 0, progress)
    queue = iter(runs)
    # (the client, its local cluster and the futures' as_completed, made at the first run that
    # is not cached)
    state = {'client': None, 'cluster': None, 'done': None}
    futures = {}

    def record(index, values, key, res):
        out[index] = dict(res, key=key, run=index, values=values)

    def top_up():
        # (a bounded number of runs in flight, more made and submitted as runs finish: the
        # driver and the scheduler hold a window of tasks, not the whole campaign)
        while state['client'] is None or len(futures) < IN_FLIGHT_PER_WORKER * _workers(
                state['client']):
            r = next(queue, None)
            if r is None:
                return
            k = r.key(code)
            out.append(None)
            res = cached(out_dir, k)
            if res is not None:
                record(r.index, r.values, k, res)
                bar.skip()
                continue
            if state['client'] is None:
                from dask.distributed import as_completed
                state['client'], state['cluster'] = make_client(scheduler, workers)
                state['done'] = as_completed()
            fut = state['client'].submit(execute, r.spec, run_dir(out_dir, r.index),
                                         key='run-%d-%s' % (r.index, k), pure=False)
            futures[fut] = (r.index, r.values, k)
            state['done'].add(fut)

    try:
        top_up()
        for fut in state['done'] or ():
            index, values, k = futures.pop(fut)
            try:
                res = fut.result()
            except Exception as exc:        # (a worker lost for good, a task killed)
                res = {'status': 'error', 'error': 'dask: %s: %s'
                       % (type(exc).__name__, exc), 'wall_s': None}
            _store(out_dir, k, res)
            record(index, values, k, res)
            bar.update(res)
            fut.release()                   # (the driver keeps no result it stored)
            top_up()
    finally:
        if state['client'] is not None:
            state['client'].close()
        if state['cluster'] is not None:
            state['cluster'].close()
    bar.end()
    return out


class _Progress:
    """
    ``[#####     ] 120/1000 runs, 3 failed, 2 not finite, 41 s, about 300 s left`` on stderr.

    Failed: a run that raised or ran out of time; not finite: a run with a metric that is not
    (status ``nan``: for some studies an answer, a diverged flight).
    """

    def __init__(self, total, done, show):
        self.total, self.done, self.failed, self.show = total, done, 0, show
        self.nan = 0
        self.t0, self.start_done = time.monotonic(), done
        self._draw()

    def skip(self):
        """Count one run found in the cache (not in the rate)."""
        self.done += 1
        self.start_done += 1
        self._draw()

    def update(self, res):
        """Count one finished run."""
        self.done += 1
        self.failed += res.get('status') not in ('ok', 'nan')
        self.nan += res.get('status') == 'nan'
        self._draw()

    def _draw(self):
        if not self.show:
            return
        wall = time.monotonic() - self.t0
        new = self.done - self.start_done
        left = (self.total - self.done) * wall / new if new else None
        print('\r  [%-30s] %d/%d runs, %d failed%s, %.0f s%s   '
              % ('#' * int(30 * self.done / max(self.total, 1)), self.done, self.total,
                 self.failed, ', %d not finite' % self.nan if self.nan else '', wall,
                 '' if left is None else ', about %.0f s left' % left),
              end='', file=sys.stderr, flush=True)

    def end(self):
        """End the line."""
        if self.show:
            print(file=sys.stderr)

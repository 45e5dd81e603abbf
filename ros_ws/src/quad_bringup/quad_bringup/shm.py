"""
Fast DDS shared memory that dead processes left in ``/dev/shm``: found and removed.

A Fast DDS participant on shared memory makes a segment (``fastrtps_<id>``, its lock file
``fastrtps_<id>_el``) and a port per listener (``fastrtps_port<N>``, ``..._el``), with named
semaphores beside them (``sem.fastrtps_*``). A process killed with SIGKILL removes none of
them; ``fastdds shm clean`` removes only the zombie ports. Later graphs on the machine pay for
them (the 5-agent graph flew at a real-time factor of 0.55-0.60 with 655 left over, 0.74
without). :func:`remove_stale` removes every such file that no live process maps or holds
open, before a harness starts a graph.

No rclpy: plain files and ``/proc``.
"""

import os
import time

#: where POSIX shared memory lives on Linux
SHM_DIR = '/dev/shm'
#: Fast DDS's files there (segments, ports, their lock files and semaphores)
PREFIXES = ('fastrtps_', 'sem.fastrtps_')
#: files younger than this (s) are kept: a participant being created right now may not have
#: mapped them yet
MIN_AGE_S = 60.0


def in_use(shm_dir=SHM_DIR, proc_dir='/proc'):
    """
    Return the paths under ``shm_dir`` that some live process maps or holds open.

    :param shm_dir: the shared-memory folder.
    :param proc_dir: the proc file system.
    :returns: set of str.
    """
    used = set()
    for pid in filter(str.isdigit, os.listdir(proc_dir)):
        try:
            with open(os.path.join(proc_dir, pid, 'maps')) as f:
                used.update(ln.split(None, 5)[5].strip() for ln in f
                            if shm_dir + '/' in ln and len(ln.split(None, 5)) == 6)
            fd_dir = os.path.join(proc_dir, pid, 'fd')
            for fd in os.listdir(fd_dir):
                try:
                    used.add(os.readlink(os.path.join(fd_dir, fd)))
                except OSError:
                    continue
        except OSError:
            continue
    return used


def stale(shm_dir=SHM_DIR, min_age_s=MIN_AGE_S, used=None, now=None):
    """
    Return the Fast DDS files in ``shm_dir`` that no live process uses, at least this old.

    :param shm_dir: the shared-memory folder.
    :param min_age_s: keep files modified less than this long ago (s).
    :param used: paths in use (default :func:`in_use`).
    :param now: the time to age them against (default: now).
    :returns: sorted list of paths.
    """
    if not os.path.isdir(shm_dir):
        return []
    now = time.time() if now is None else now
    old = []
    for name in os.listdir(shm_dir):
        path = os.path.join(shm_dir, name)
        try:
            if name.startswith(PREFIXES) and now - os.stat(path).st_mtime >= min_age_s:
                old.append(path)
        except OSError:
            continue
    if not old:
        return []           # (reading every process's maps costs up to 0.5 s: only if needed)
    used = in_use(shm_dir) if used is None else used
    return sorted(p for p in old if p not in used)


def remove_stale(shm_dir=SHM_DIR, min_age_s=MIN_AGE_S, say=False):
    """
    Remove the files :func:`stale` finds; return how many were removed.

    :param shm_dir: the shared-memory folder.
    :param min_age_s: as for :func:`stale`.
    :param say: print how many, when any (a flight's output is its log).
    :returns: int.
    """
    removed = 0
    for path in stale(shm_dir, min_age_s):
        try:
            os.unlink(path)
            removed += 1
        except OSError:
            continue
    if say and removed:
        print('shared memory: removed %d Fast DDS file(s) that processes gone left in %s'
              % (removed, shm_dir), flush=True)
    return removed

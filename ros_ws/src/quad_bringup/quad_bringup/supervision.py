"""
The fault policy of a running graph: what each thing its processes did means (no rclpy).

The harness (:class:`quad_bringup.harness.Harness`) watches the processes and the ROS graph and
hands :class:`Supervisor` the facts: a process exited (and whether the harness had signalled
it), was found stopped or continued, was started again and publishes again, a process of
another host left the graph or came back, the clock ended. The supervisor decides: it records
each as a fault (sim time, wall time, process, what), keeps the full names of the nodes that are
gone (which the harness announces on ``/graph/gone``, so every lock-step wait for them ends),
says which dead processes to start again, and refuses to go on in a ``strict`` run.
"""

import signal

from quad_core.errors import ProcessDied

#: the roles a respawn never starts again: the clock (the run's end) and the recorder (its bag
#: folder exists)
NOT_RESPAWNED = ('clock', 'recorder')


def describe_exit(status):
    """
    Return how a process ended, in words.

    :param status: exit status (negative: the signal that ended it).
    :returns: str.
    """
    if status < 0:
        try:
            return 'killed by %s' % signal.Signals(-status).name
        except ValueError:
            return 'killed by signal %d' % -status
    return 'exited with status %d' % status


class Supervisor:
    """
    The faults of one run and the nodes gone, from the facts the harness reports.

    :param graph: the :class:`quad_bringup.graph.GraphSpec` (process name -> its ROS nodes).
    :param observer: the harness's observer: its ``t_ns`` stamps the faults, and it is told
        ``node_gone`` / ``node_back``.
    :param wall_s: callable returning the wall seconds since the run began, or None.
    :param strict: a process that exits unasked raises :class:`ProcessDied`.
    :param respawn: a dead process (not of :data:`NOT_RESPAWNED`) is to be started again.
    """

    def __init__(self, graph, observer, wall_s, strict=False, respawn=False):
        self.graph, self.observer, self.wall_s = graph, observer, wall_s
        self.strict, self.respawn = strict, respawn
        self.faults = []
        self.gone = set()           # full names of the nodes gone now
        self.signalled = {}         # process -> the signal the harness sent it on purpose
        self.stopped = set()        # processes found stopped (SIGSTOP)
        self.respawning = {}        # process -> its publisher endpoints at the death
        self._seen_exit = set()
        self._remote_seen, self._remote_left = set(), set()

    def fault(self, name, what):
        """
        Record and print a fault.

        :param name: process name.
        :param what: what happened.
        """
        t_ns = self.observer.t_ns
        wall = self.wall_s()
        f = {'t_s': None if t_ns is None else round(t_ns * 1e-9, 3),
             'wall_s': None if wall is None else round(wall, 3),
             'node': name, 'nodes': self.graph.node(name).ros_names(), 'what': what}
        self.faults.append(f)
        print('FAULT at t=%s s: %s %s' % ('-' if f['t_s'] is None else '%.2f' % f['t_s'],
                                          name, what), flush=True)

    def signal_sent(self, name, sig):
        """
        Note that the harness sent ``sig`` to process ``name`` on purpose.

        :param name: process name.
        :param sig: signal number.
        """
        self.signalled[name] = sig

    def new_exits(self, statuses):
        """
        Return the processes among ``statuses`` whose exit is not recorded yet (not the clock).

        :param statuses: process name -> exit status, or None while it runs.
        :returns: list of names.
        """
        return [n for n, s in statuses.items()
                if s is not None and n != 'clock' and n not in self._seen_exit]

    def exited(self, dead, statuses, log_tail=None):
        """
        Record processes that exited; return those to start again.

        :param dead: names from :meth:`new_exits`.
        :param statuses: process name -> exit status.
        :param log_tail: callable name -> the end of its log (for the strict error).
        :returns: list of names to respawn.
        :raises ProcessDied: (``strict`` only) naming one that exited unasked.
        """
        unasked = [n for n in dead if n not in self.signalled]
        if self.strict and unasked:
            raise ProcessDied('process %s exited early:\n%s'
                              % (unasked, log_tail(unasked[0]) if log_tail else ''))
        for n in dead:
            self._seen_exit.add(n)
            self.fault(n, describe_exit(statuses[n]))
            self.gone.update(self.graph.node(n).ros_names())
            self.observer.node_gone(self.graph.node(n))
        return [n for n in dead
                if self.respawn and self.graph.node(n).role not in NOT_RESPAWNED]

    def respawned(self, name, pid, endpoints):
        """
        Record that process ``name`` was started again.

        :param name: process name.
        :param pid: its new process id.
        :param endpoints: the publisher endpoint ids its nodes had at the death (the new ones
            are told apart from those).
        """
        self.respawning[name] = endpoints
        self._seen_exit.discard(name)
        self.signalled.pop(name, None)
        self.fault(name, 'respawned (pid %d)' % pid)

    def publishing(self, name, running, endpoints):
        """
        Look at a respawned process again; return whether its nodes are back.

        :param name: a process of :attr:`respawning`.
        :param running: whether it still runs (if not, its exit is recorded as a death).
        :param endpoints: its nodes' publisher endpoint ids now.
        :returns: bool.
        """
        if not running:
            del self.respawning[name]
            return False
        if not endpoints - self.respawning[name]:
            return False
        del self.respawning[name]
        self.gone.difference_update(self.graph.node(name).ros_names())
        self.observer.node_back(self.graph.node(name))
        self.fault(name, 'back (its nodes publish again)')
        return True

    def remote(self, spec, here, host):
        """
        Record whether another host's process is in the graph; return whether that changed.

        A host that dies or is cut off stops announcing its participants; after their lease
        their publishers leave the graph, and the fault policy applies to them as to a local
        death; when they are back, so are they.

        :param spec: its :class:`quad_bringup.graph.NodeSpec`.
        :param here: every topic it publishes has a publisher now.
        :param host: its host.
        :returns: bool (the nodes gone changed).
        """
        name = spec.name
        if here and name not in self._remote_seen:
            self._remote_seen.add(name)
        elif not here and name in self._remote_seen and name not in self._remote_left:
            self._remote_left.add(name)
            self.fault(name, 'left the graph (host %s unreachable or dead)' % host)
            self.gone.update(spec.ros_names())
            self.observer.node_gone(spec)
            return True
        elif here and name in self._remote_left:
            self._remote_left.discard(name)
            self.fault(name, 'back in the graph (host %s)' % host)
            self.gone.difference_update(spec.ros_names())
            self.observer.node_back(spec)
            return True
        return False

    def stop_state(self, name, stopped):
        """
        Record a running process found stopped (SIGSTOP: hung) or continued again.

        :param name: process name.
        :param stopped: whether its process group is stopped now.
        """
        if stopped and name not in self.stopped:
            self.stopped.add(name)
            self.fault(name, 'stopped (SIGSTOP): hung')
        elif not stopped and name in self.stopped:
            self.stopped.discard(name)
            self.fault(name, 'continued (SIGCONT)')

    def clock_ended(self, status, t_ns, end_ns):
        """
        Record the clock's end as a fault unless it exited 0 at the run's end.

        :param status: its exit status.
        :param t_ns: the last sim time seen, or None.
        :param end_ns: the sim time the run was to reach (less what may still be unseen).
        """
        if status != 0 or t_ns is None or t_ns < end_ns:
            self.fault('clock', describe_exit(status) + (
                '' if status != 0 else ' before the end of the run') + ': the run ends')

"""
The project's error types, in one hierarchy (no rclpy).

::

    QuadError
     +-- ConfigError (ValueError)      a parameter or configuration file is malformed; the
     |    |                            message names the file and the key
     |    +-- TopologyError            a digraph is malformed or leaves agents unreachable
     |    +-- DomainInUse              the chosen ROS domain already has a graph running
     |                                 (a bad input: nothing was started)
     +-- StartTimeout (TimeoutError)   nodes never appeared: a host plan's, or another host's
     |                                 clock (the plan, or the network)
     +-- ProcessDied (RuntimeError)    a process of the graph died while the run went on
     |                                 (a ``strict`` harness)
     +-- TimeLimitExceeded             an offline run went past its wall-time deadline
          (TimeoutError)               (a campaign's ``time_limit_s``)

A tool's command line turns a :class:`ConfigError` into exit status 2 with its message.
"""

import time


class QuadError(Exception):
    """Base of the project's own errors."""


class ConfigError(QuadError, ValueError):
    """A parameter or configuration file is malformed; the message names the key."""


class TopologyError(ConfigError):
    """A graph is malformed or leaves agents unreachable from the leader."""


class DomainInUse(ConfigError):
    """The ROS domain already has a graph running (a bad input: nothing was started)."""


class StartTimeout(QuadError, TimeoutError):
    """Nodes of a host plan never appeared (the plan, or the network)."""


class ProcessDied(QuadError, RuntimeError):
    """A process of the graph died while the run went on (``strict`` harness)."""


class TimeLimitExceeded(QuadError, TimeoutError):
    """An offline run went past its wall-time deadline (a campaign's ``time_limit_s``)."""


def check_deadline(deadline, t):
    """
    Raise :class:`TimeLimitExceeded` when the wall clock is past ``deadline``.

    :param deadline: ``time.monotonic()`` value, or None (no limit).
    :param t: the run's sim time (s), for the message.
    """
    if deadline is not None and time.monotonic() > deadline:
        raise TimeLimitExceeded('past its time limit at t=%.2f s of sim time' % t)

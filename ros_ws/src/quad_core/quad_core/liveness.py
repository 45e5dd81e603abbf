"""
Which publishers are gone: the graph supervisor's announcement, read by every waiting node.

A process killed with SIGKILL (or one that crashed) leaves its DDS endpoints in every other
participant's view of the graph until its lease expires (Fast DDS: 20 s by default), so
``count_publishers`` cannot tell a dead publisher from a live one in time. The process that
started the graph (the harness, :mod:`quad_bringup.harness`) watches its processes at 20 Hz
and publishes the full names of the nodes that are gone on :data:`quad_core.names.GRAPH_GONE`
(std_msgs/String, latched, comma-separated). A topic is alive while it has a publisher that
is not in that list, so a lock-step wait stops waiting for a dead node within a few tens of
milliseconds. Without a supervisor (nodes started by hand) the list stays empty and this is
``count_publishers``.
"""

import time

from std_msgs.msg import String

from . import names
from .qos import LATCHED_QOS


def full_name(namespace, name):
    """
    Return a node's full name (``/quad1/sim_node``).

    :param namespace: node namespace (``/`` or ``/quad1``).
    :param name: node name.
    :returns: str.
    """
    return namespace.rstrip('/') + '/' + name


def node_names_in_domain(node):
    """
    Return the full names of the nodes ``node`` sees in its domain (itself included).

    :param node: an rclpy node.
    :returns: set of str.
    """
    return {full_name(ns, n) for n, ns in node.get_node_names_and_namespaces()}


def encode_gone(full_names):
    """
    Return the /graph/gone text of a set of full node names.

    :param full_names: iterable of str.
    :returns: str.
    """
    return ','.join(sorted(full_names))


def decode_gone(text):
    """
    Return the set of full node names of a /graph/gone text.

    :param text: str.
    :returns: frozenset of str.
    """
    return frozenset(n for n in text.split(',') if n.startswith('/'))


class Liveness:
    """
    The gone list as one node sees it.

    :param node: the rclpy node (subscribes to /graph/gone).
    :param on_change: optional callable, called when the list changes.
    :param max_age_s: how long a count is reused (a graph query is not free).
    """

    def __init__(self, node, on_change=None, max_age_s=0.05):
        self.node = node
        self.gone = frozenset()
        self.on_change = on_change
        self.max_age_s = max_age_s
        self._counts = {}
        node.create_subscription(String, names.GRAPH_GONE, self._cb, LATCHED_QOS)

    def _cb(self, msg):
        gone = decode_gone(msg.data)
        if gone != self.gone:
            self.gone = gone
            self._counts.clear()
            if self.on_change is not None:
                self.on_change()

    def publishers(self, topic, sub=None):
        """
        Return the number of publishers on ``topic`` whose nodes are not gone.

        :param topic: topic name (relative names resolve in the node's namespace).
        :param sub: optional subscription to the topic: while nothing is gone, its matched
            count (free) instead of a graph query.
        :returns: int (at most ``max_age_s`` old).
        """
        if sub is not None and not self.gone:
            return sub.get_publisher_count()
        if not self.gone:
            return self._cached(topic, self.node.count_publishers)
        return self._cached(topic, lambda t: sum(1 for i in self._infos(t) if not i[1]))

    def dead(self, topic):
        """
        Return whether the graph lists publishers of ``topic`` and all are announced gone.

        False while nothing is gone and for a topic without any publisher in the graph, so a
        subscription that has not matched yet (discovery at start, a subscription made at a
        graph switch) is never mistaken for a dead publisher.

        :param topic: topic name.
        :returns: bool (at most ``max_age_s`` old).
        """
        if not self.gone:
            return False
        return self._cached(('dead', topic), lambda _: self._all_gone(topic))

    def _all_gone(self, topic):
        infos = self._infos(topic)
        return bool(infos) and all(gone for _, gone in infos)

    def _infos(self, topic):
        """Return (full node name, gone) of each publisher the graph lists on ``topic``."""
        out = []
        for i in self.node.get_publishers_info_by_topic(topic):
            name = full_name(i.node_namespace, i.node_name)
            out.append((name, name in self.gone))
        return out

    def _cached(self, key, compute):
        now = time.monotonic()
        hit = self._counts.get(key)
        if hit is None or now - hit[0] >= self.max_age_s:
            hit = self._counts[key] = (now, compute(key))
        return hit[1]

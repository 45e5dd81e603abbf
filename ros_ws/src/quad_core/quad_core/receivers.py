"""
Hold back a lock-step publication until the nodes that are to take it subscribe.

Odometry, commands, estimates and the leader's state are volatile (no history replayed to a
late joiner such as ``ros2 topic echo``), so a sample published before a reader's
subscription has matched the writer never reaches that reader. An estimator subscribes to a
new in-neighbour at the graph switch; in lock-step it waits for that neighbour's sample of
the switching instant, so that sample must not go out before the subscription is there. The
sender knows the schedule, hence who takes its sample of each instant; :class:`ReceiverGate`
lets it publish once every such node is listed among the topic's subscriptions (the graph
lists a remote subscription once this participant has discovered it, which is when its
writer matches it), waiting at most ``wait_s`` of wall time for any one receiver (then it is
counted as unconfirmed and not waited for again while it stays a receiver). A receiver whose
node is not in the graph (this run has no such agent, or it is gone) is not waited for.
"""

import time

from .config import Param
from .liveness import full_name, node_names_in_domain

#: a sample held longer than this (wall s) is logged, with what it waited for
SLOW_WAIT_S = 0.5

#: the parameters of a node that gates its samples (the estimators and the leader)
RECEIVER_PARAMS = (
    Param('receiver_wait_s', 1.0, 'lock-step: longest wall wait for an estimator that is to '
          'take a sample to subscribe, then it is published without it (s; a hung receiver '
          'cannot subscribe: the wait is short; 0: samples are not held)', lo=0.0),
    Param('receiver_node_format', '/quad{}/estimator_node',
          'full name of agent i\'s estimator node, {} replaced by i'),
)


class ReceiverGate:
    """
    The receivers of one publisher, confirmed by the graph.

    A receiver counts as subscribed once the graph lists its subscription and the writer has
    paired with as many readers as the graph lists on the topic. Nothing less will do: a
    sample written before the writer paired with a reader never reaches it (volatile), and in
    lock-step that reader would then wait for it in vain and step without it, so the graph
    would no longer equal the offline run. (An earlier rule also took a listed reader after
    50 ms, or a grown matched count; under load or through a discovery server the writer can
    pair later than that, and a sample was lost at a switch.) While the counts disagree for
    another reason (a reader with incompatible QoS is listed but never paired; a dropped
    subscription is still listed) the sample waits up to ``wait_s``, then goes out with a
    warning, counted in ``unconfirmed``.

    A receiver that has been announced gone (killed) is confirmed again only by a subscription
    of its new life: the graph keeps listing the dead process's endpoints, under the same node
    name, until their lease expires (Fast DDS: 20 s), and the writer stays paired with them,
    so the old rule confirmed a respawned estimator by its ghost and the sample of the switch
    went out before the new subscription had paired (seen: the respawned estimator then left
    its new neighbour out for ten periods). The gate remembers the endpoint ids (GIDs) it saw
    for each receiver, and after a death takes only ids it has not seen.

    :param node: the rclpy node that publishes.
    :param publisher: its publisher.
    :param wait_s: longest wall wait for a receiver (s).
    :param gone: optional callable returning the full names of nodes that are gone (never
        waited for).
    :param wait_absent: also wait (up to ``wait_s``) for a receiver whose node is not in the
        graph yet (at start, when discovery may not have found it), instead of publishing
        without it.
    """

    def __init__(self, node, publisher, wait_s, gone=None, wait_absent=False):
        self.node = node
        self.wait_absent = wait_absent
        self.publisher = publisher
        self.topic = publisher.topic_name
        self.wait_s = wait_s
        self.gone = gone or (lambda: ())
        self.confirmed = set()
        self.seen = {}          # receiver -> GIDs of its subscriptions listed so far
        self.died = set()       # receivers announced gone since their last confirmation
        self.waiting_since = self.listed_at = None
        self.unconfirmed = 0
        self.waits = 0
        self.counted = False

    def ready(self, receivers):
        """
        Return whether every receiver of the next sample subscribes (or was waited for).

        A receiver that stops being one is forgotten, so it is confirmed again when it is one
        again (it made a new subscription then).

        :param receivers: full node names (``/quad3/estimator_node``) that take the sample.
        :returns: bool; False means: try again shortly.
        """
        want = set(receivers)
        gone = set(self.gone())
        self.died |= (want | self.confirmed) & gone
        self.confirmed &= want
        self.confirmed -= gone
        need = want - self.confirmed - gone
        if not need:
            self._done()
            return True
        now = time.monotonic()
        if self.waiting_since is None:
            self.waiting_since = now
        listed, present, gids = self._listed()
        missing = need - present
        if missing and not self.wait_absent:
            # a receiver that is not in the graph at all (not started in this run) is not
            # waited for (nor confirmed: it is looked for again next time)
            nodes = node_names_in_domain(self.node)
            need -= missing - nodes
            missing &= nodes
            if not need:
                self._done()
                return True
        if not missing and self.publisher.get_subscription_count() >= len(listed):
            self._confirm(need & present, gids)
            held = now - self.waiting_since
            if held > SLOW_WAIT_S:
                self.node.get_logger().info(
                    'a sample on %s waited %.2f s wall for %s (listed after %.2f s; then %d '
                    'readers listed, %d paired)' % (
                        self.topic, held, sorted(need), (self.listed_at or now) -
                        self.waiting_since, len(listed),
                        self.publisher.get_subscription_count()))
            self._done()
            return True
        if not missing and self.listed_at is None:
            self.listed_at = now
        if now - self.waiting_since < self.wait_s:
            return self._not_yet()
        self._give_up(missing, need, len(listed))
        self._confirm(need, gids)
        self._done()
        return True

    def _listed(self):
        """
        Return the topic's listed subscriptions, the nodes they belong to and their GIDs.

        A receiver announced gone is not present by the endpoints of its previous life (the
        graph lists them until their lease expires).

        :returns: (list of endpoint infos, set of full node names, {name: set of GIDs}).
        """
        listed = self.node.get_subscriptions_info_by_topic(self.topic)
        present, gids = set(), {}
        for info in listed:
            name = full_name(info.node_namespace, info.node_name)
            gid = tuple(getattr(info, 'endpoint_gid', None) or ())
            if name in self.died and gid in self.seen.get(name, ()):
                continue            # its previous life's, listed until the lease expires
            present.add(name)
            gids.setdefault(name, set()).add(gid)
            if name not in self.died:
                self.seen.setdefault(name, set()).add(gid)
        return listed, present, gids

    def _give_up(self, missing, need, n_listed):
        """
        Count and log the receivers that were waited for ``wait_s`` in vain.

        :param missing: receivers with no listed subscription.
        :param need: receivers still unconfirmed.
        :param n_listed: how many readers the graph lists on the topic.
        """
        if missing:
            self.unconfirmed += len(missing)
            self.node.get_logger().warn(
                'no subscription of %s on %s after %.1f s wall: published without it (%d so '
                'far)' % (sorted(missing), self.topic, self.wait_s, self.unconfirmed))
        else:
            self.unconfirmed += len(need)
            self.node.get_logger().warn(
                'the writer of %s paired with %d of the %d listed readers after %.1f s wall '
                '(a reader with incompatible QoS?): published, %s may miss it (%d so far)'
                % (self.topic, self.publisher.get_subscription_count(), n_listed,
                   self.wait_s, sorted(need), self.unconfirmed))

    def _confirm(self, receivers, gids):
        self.confirmed |= receivers
        for r in receivers:
            self.seen.setdefault(r, set()).update(gids.get(r, ()))
            self.died.discard(r)

    def _not_yet(self):
        if not self.counted:
            self.counted = True
            self.waits += 1
        return False

    def _done(self):
        self.waiting_since = self.listed_at = None
        self.counted = False


#: the parameters of a node whose first samples wait for their readers (the start protocol)
START_PARAMS = (
    Param('first_sample_readers', [''], 'full names of the nodes (``/quad1/controller_node``) '
          'that must have subscribed to this node\'s data topic, and been paired with its '
          'writer, before its first sample goes out: the topic is volatile, so a sample sent '
          'before then would never reach them ([\'\']: none, publish at once)'),
    Param('first_sample_wait_s', 10.0, 'longest wall wait for first_sample_readers; then the '
          'samples go out without the missing ones (logged and counted) (s)', lo=0.0),
)

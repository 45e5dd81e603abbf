"""The receiver gate: a sample waits for the subscriptions of the nodes that take it."""

import time
from types import SimpleNamespace

from quad_core.receivers import ReceiverGate


class _Logger:
    def __init__(self):
        self.lines = []

    def warn(self, text):
        self.lines.append(text)


class _Graph:
    """What the gate asks a node and a publisher: listed subscriptions, nodes, matched."""

    def __init__(self):
        self.subs = []          # (namespace, name[, gid]) listed on the topic
        self.nodes = set()      # (namespace, name)
        self.matched = 0
        self.log = _Logger()

    def get_subscriptions_info_by_topic(self, topic):
        assert topic == '/quad2/estimate'
        return [SimpleNamespace(node_namespace=s[0], node_name=s[1],
                                endpoint_gid=list(s[2] if len(s) > 2 else (1, 2, 3)))
                for s in self.subs]

    def get_node_names_and_namespaces(self):
        return [(n, ns) for ns, n in self.nodes]

    def get_subscription_count(self):
        return self.matched

    def get_logger(self):
        return self.log


def _gate(wait_s=1.0, gone=()):
    g = _Graph()
    g.topic_name = '/quad2/estimate'
    return g, ReceiverGate(g, g, wait_s, gone=lambda: gone)


def test_a_sample_waits_until_its_receiver_is_listed_and_matched():
    g, gate = _gate()
    g.nodes = {('/quad5', 'estimator_node')}
    g.subs, g.matched = [('/', 'recorder')], 1
    assert gate.ready([])                                   # nobody takes it
    assert not gate.ready(['/quad5/estimator_node'])        # a node, not subscribed yet
    g.subs.append(('/quad5', 'estimator_node'))
    assert not gate.ready(['/quad5/estimator_node'])        # listed, the writer not paired
    g.matched = 2
    assert gate.ready(['/quad5/estimator_node'])
    assert gate.ready(['/quad5/estimator_node'])            # confirmed: no graph query
    assert gate.waits == 1 and gate.unconfirmed == 0


def test_a_listed_receiver_waits_until_the_writer_paired_with_every_listed_reader():
    g, gate = _gate(wait_s=2.0)
    g.nodes = {('/quad5', 'estimator_node')}
    g.subs, g.matched = [('/', 'recorder')], 1
    assert not gate.ready(['/quad5/estimator_node'])
    g.subs.append(('/quad5', 'estimator_node'))
    # listed, the writer not paired yet: neither time (the old 50 ms rule) nor another
    # reader pairing meanwhile lets the sample out
    time.sleep(0.06)
    assert not gate.ready(['/quad5/estimator_node'])
    g.subs.append(('/', 'markers'))
    g.matched = 2
    assert not gate.ready(['/quad5/estimator_node'])        # 2 of 3 paired
    g.matched = 3
    assert gate.ready(['/quad5/estimator_node'])
    assert gate.unconfirmed == 0


def test_a_reader_that_never_pairs_costs_the_wait_then_a_warning():
    g, gate = _gate(wait_s=0.05)
    g.nodes = {('/quad5', 'estimator_node')}
    g.subs, g.matched = [('/', 'echo'), ('/quad5', 'estimator_node')], 1   # echo: incompatible
    assert not gate.ready(['/quad5/estimator_node'])
    time.sleep(0.06)
    assert gate.ready(['/quad5/estimator_node'])            # waited wait_s: published
    assert gate.unconfirmed == 1 and 'paired with 1 of the 2 listed' in g.log.lines[0]


def test_absent_and_gone_receivers_are_not_waited_for_and_a_timeout_is_counted():
    g, gate = _gate(wait_s=0.05, gone={'/quad4/estimator_node'})
    # agent 3 has no node in this run, agent 4 died: nothing to wait for
    assert gate.ready(['/quad3/estimator_node', '/quad4/estimator_node'])
    g.nodes = {('/quad5', 'estimator_node')}
    assert not gate.ready(['/quad5/estimator_node'])
    time.sleep(0.06)
    assert gate.ready(['/quad5/estimator_node'])            # waited wait_s: published
    assert gate.unconfirmed == 1 and 'no subscription' in g.log.lines[0]
    assert gate.ready(['/quad5/estimator_node'])            # not waited for again


def test_a_receiver_that_stops_being_one_is_confirmed_again_when_it_returns():
    g, gate = _gate()
    g.nodes = {('/quad5', 'estimator_node')}
    g.subs, g.matched = [('/quad5', 'estimator_node')], 1
    assert gate.ready(['/quad5/estimator_node'])
    assert gate.ready([])                                   # the graph switched away
    g.subs, g.matched = [], 0                               # and it dropped its subscription
    assert not gate.ready(['/quad5/estimator_node'])        # back: its new one is awaited
    assert gate.waits == 1                                # (the first took no wait)


def test_a_respawned_receiver_is_confirmed_by_its_new_subscription_not_its_ghost():
    gone = set()
    g = _Graph()
    g.topic_name = '/quad2/estimate'
    gate = ReceiverGate(g, g, 0.05, gone=lambda: gone)
    g.nodes = {('/quad3', 'estimator_node')}
    g.subs, g.matched = [('/quad3', 'estimator_node', (7,))], 1
    assert gate.ready(['/quad3/estimator_node'])
    gone.add('/quad3/estimator_node')                       # killed: its endpoints linger
    assert gate.ready(['/quad3/estimator_node'])            # gone: not waited for
    assert gate.ready([])
    gone.clear()                                            # respawned and back
    assert not gate.ready(['/quad3/estimator_node'])        # the ghost does not count
    g.subs.append(('/quad3', 'estimator_node', (8,)))
    assert not gate.ready(['/quad3/estimator_node'])        # its new one, not paired yet
    g.matched = 2
    assert gate.ready(['/quad3/estimator_node'])
    assert gate.unconfirmed == 0
    assert gate.ready([])
    g.subs.pop()                                            # it drops it and makes another
    g.subs.append(('/quad3', 'estimator_node', (9,)))
    assert gate.ready(['/quad3/estimator_node'])            # alive: no ghost rule


def test_wait_absent_waits_for_a_receiver_discovery_has_not_found_yet():
    g, gate = _gate(wait_s=2.0)
    # not a node of the graph yet: an ordinary gate does not wait for it, the start's does
    assert gate.ready(['/quad5/estimator_node'])
    gate.wait_absent = True
    assert not gate.ready(['/quad5/estimator_node'])
    g.nodes = {('/quad5', 'estimator_node')}
    g.subs, g.matched = [('/', 'recorder'), ('/quad5', 'estimator_node')], 1
    assert not gate.ready(['/quad5/estimator_node'])        # 1 of 2 paired
    time.sleep(0.06)
    assert not gate.ready(['/quad5/estimator_node'])        # nor after a while
    g.matched = 2
    assert gate.ready(['/quad5/estimator_node'])            # every listed reader paired
    assert gate.unconfirmed == 0


def test_wait_absent_gives_up_after_wait_s_on_a_receiver_that_never_comes():
    g, gate = _gate(wait_s=0.05)
    gate.wait_absent = True
    assert not gate.ready(['/quad5/estimator_node'])
    time.sleep(0.06)
    assert gate.ready(['/quad5/estimator_node'])
    assert gate.unconfirmed == 1 and '/quad5/estimator_node' in g.log.lines[0]


class _Timer:
    def __init__(self, period, cb):
        self.period, self.cb = period, cb


class _Node(_Graph):
    """A node that records what is published and the timers it makes."""

    def __init__(self):
        super().__init__()
        self.topic_name = '/quad2/estimate'
        self.sent = []
        self.timers = []
        self.destroyed = []

    def publish(self, msg):
        self.sent.append(msg)

    def create_timer(self, period, cb, clock=None):
        self.timers.append(_Timer(period, cb))
        return self.timers[-1]

    def destroy_timer(self, timer):
        self.destroyed.append(timer)

    def info(self, text):
        self.log.lines.append(text)


def test_held_publisher_keeps_samples_in_order_until_its_readers_are_paired():
    from std_msgs.msg import String
    from quad_core.node_utils import HeldPublisher
    g = _Node()
    g.log.info = g.info
    pub = HeldPublisher(g, g, ['/quad2/controller_node', '/recorder', ''], 1.0)
    msg = String(data='t0')
    assert not pub.publish(msg)
    msg.data = 't1'                         # the node reuses its message object
    assert not pub.publish(msg)
    assert g.sent == [] and len(g.timers) == 1
    g.nodes = {('/quad2', 'controller_node'), ('/', 'recorder')}
    g.subs = [('/quad2', 'controller_node'), ('/', 'recorder')]
    g.matched = 1
    assert not g.timers[0].cb()             # one of two paired
    g.matched = 2
    assert g.timers[0].cb()
    assert [m.data for m in g.sent] == ['t0', 't1']
    assert g.destroyed == g.timers
    msg.data = 't2'
    assert pub.publish(msg) and g.sent[-1] is msg       # open: straight through
    assert 'the first 2 sample(s)' in g.log.lines[-1]


def test_held_publisher_without_readers_or_wait_publishes_at_once():
    from std_msgs.msg import String
    from quad_core.node_utils import HeldPublisher
    for readers, wait_s in (([''], 10.0), (['/recorder'], 0.0)):
        g = _Node()
        pub = HeldPublisher(g, g, readers, wait_s)
        assert pub.publish(String(data='x')) and len(g.sent) == 1 and not g.timers

"""
Estimator node: one agent's distributed sliding-mode estimate of the virtual leader.

Subscribes ``/clock``, ``/topology/graphs`` (the switching schedule, latched) and
``/leader/bounds`` (latched; warns at start if a gain does not exceed its bound), and, at every
moment, the current in-neighbours' topics: ``/leader/state`` when a_i0 > 0 and
``/quad<j>/estimate`` for each agent j with a_ij > 0. Those subscriptions are created and
destroyed at the scheduled switching instants (sim time), those of the next graph
``subscribe_ahead_s`` before its instant (free-running: a neighbour subscribed only at the
switch has no sample there yet and would be left out); data from a non-neighbour never enters
the update, and the samples of a neighbour are dropped when it stops being one.
Publishes its own ``estimate`` (trajectory_msgs/JointTrajectory, :func:`quad_core.msgs.
fill_reference`; the yaw is an unwrapped float).

Stepping: every ``1 / rate_hz`` of sim time the estimate advances over one period in
``substeps_n`` Euler steps (:class:`quad_estimator.smc.LeaderEstimator`) using the in-neighbours'
samples stamped at the period's start. In lock-step it waits for all of them (up to
``lockstep_wait_s`` of wall time); a neighbour that has not published, or has been silent for
more than ``neighbour_timeout_s`` of sim time, is left out of the update and reported, and a
late one is used extrapolated from its newest sample.
"""

import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray, String
from trajectory_msgs.msg import JointTrajectory

from quad_core import names
from quad_core.diagnostics import Diagnostics
from quad_core.health import WARN
from quad_core.liveness import Liveness
from quad_core.msgs import (labelled_values, reference_bytes, reference_values_from_msg,
                            stamp_to_ns)
from quad_core.node_utils import (ConfigError, declare_table, held_publisher, QuietTimer,
                                  run_node, subscribe_clock, take_tick)
from quad_core.qos import ESTIMATE_QOS, LATCHED_QOS
from quad_core.receivers import ReceiverGate
from quad_core.ticks import TickFilter
from quad_topology.graphs import graph_index, in_neighbours, out_neighbours, parse_schedule
from quad_topology.links import LinkModel, max_age_periods

from .params import ESTIMATOR_PARAMS, GAIN_NAMES
from .smc import EstimatorGains, LeaderEstimator
from .waits import NeighbourWaits


class EstimatorNode(Node):
    """The estimator node; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('estimator_node', **kwargs)
        p = declare_table(self, ESTIMATOR_PARAMS)
        self.agent = p['agent_id']
        p0, psi0, rate = p['initial_position_m'], p['initial_yaw_rad'], p['rate_hz']
        self.substeps = p['substeps_n']
        gains = EstimatorGains(**{k: p[k] for k in GAIN_NAMES})
        self.information = p['information']     # checked by the core below
        tau = p['neighbour_rate_tau_s']
        self.lockstep = p['lockstep']
        self.wait_s = p['lockstep_wait_s']
        self.start_wait_s = p['start_wait_s']
        self.first_ns = None
        self.timeout_s = p['neighbour_timeout_s']
        self._link_model(p)
        self.ahead_s = p['subscribe_ahead_s']
        self.ticks = TickFilter(p['max_tick_jump_s'] * 1e9)
        self.published = 0
        self.subscribed_for = None
        self.subscribed_at = None
        self._topics = {}
        self._graphs = {}
        self.topic_fmt = p['estimate_topic_format']
        self.frame = p['world_frame_id']
        try:
            self.core = LeaderEstimator(p0, psi0, gains, information=self.information,
                                        neighbour_rate_tau_s=tau if tau >= 0.0 else None)
        except ValueError as exc:
            raise ConfigError(str(exc))
        self.gains = gains
        self.period_ns = int(round(1e9 / rate))
        self.pub = held_publisher(self, JointTrajectory, names.ESTIMATE, ESTIMATE_QOS, p)
        self._inputs_and_timers()
        self.receiver_fmt = p['receiver_node_format']
        self.receiver_wait_s = p['receiver_wait_s']
        self.pending = False
        self.waiting = None         # (t_ns, {j: stamp}) of the last wait (_wait_goes_on)
        self.waits = NeighbourWaits(self.wait_s, self.start_wait_s, self.receiver_wait_s)
        self.schedule = None
        self.schedule_text = None
        self.rejected_schedules = 0
        self.subs = {}
        self.samples = {}
        self.newest = {}        # in-neighbour -> the newest stamp in samples (-1: none)
        self.unsorted = set()   # in-neighbours whose samples are not in stamp order
        self.target_ns = None
        self.t_ns = None
        self.wait_started = None
        self.rejected = 0
        self.left_out = {}
        self.link_left_out = 0
        self.late = 0
        self.caught_up = 0
        self.silent = set()
        self.live = Liveness(self, on_change=self.advance)
        self.gate = ReceiverGate(self, self.pub.publisher, self.receiver_wait_s,
                                 gone=lambda: self.live.gone)
        self.diagnostics = Diagnostics(self, self._health, warn_on=(
            'rejected_samples', 'rejected_schedules', 'late_periods', 'left_out_periods',
            'rejected_ticks', 'caught_up_periods', 'unconfirmed_receivers'))
        self.graph = None
        self.get_logger().info('agent %d estimator at %.1f Hz x %d substeps, gains %s'
                               % (self.agent, rate, self.substeps, gains))

    def _link_model(self, p):
        """Build the model of the incoming links (None: unimpaired) from the parameters."""
        delays, drops = list(p['link_delay_periods']), list(p['link_dropout'])
        if len(delays) != len(drops):
            raise ConfigError('link_delay_periods and link_dropout must have one entry per '
                              'sender j = 0..n (got %d and %d)' % (len(delays), len(drops)))
        self.links = None
        if any(delays) or any(drops):
            try:
                self.links = LinkModel.for_receiver(len(delays) - 1, self.agent,
                                                    p['link_seed'], delays, drops)
            except (ValueError, IndexError) as exc:
                raise ConfigError('link model: %s' % exc)
        self.max_age = max_age_periods(self.timeout_s, 1.0 / p['rate_hz'])

    def _taken_ns(self, j):
        """
        Return the stamp of in-neighbour j's sample that this period takes, or None.

        Without a link model: the period's own. With one (:mod:`quad_topology.links`): the
        sample it delivers, or None when it leaves j out.
        """
        if self.links is None:
            return self.t_ns
        m = self.links.taken(j, self.agent, self.t_ns // self.period_ns, self.max_age)
        return None if m is None else m * self.period_ns

    def _inputs_and_timers(self):
        """Subscribe to the clock, the schedule and the leader's bounds; start the timers."""
        subscribe_clock(self, self.on_clock)
        self.create_subscription(String, names.TOPOLOGY_GRAPHS, self.on_graphs, LATCHED_QOS)
        self.create_subscription(Float64MultiArray, names.LEADER_BOUNDS, self.on_bounds,
                                 LATCHED_QOS)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        # releases lock-step waits once the messages stop (each callback checks them)
        self.quiet = QuietTimer(self, QuietTimer.period_for(self.wait_s), self.advance)
        # while a sample waits for its receivers to subscribe (ReceiverGate), every 2 ms
        self.retry = self.create_timer(0.002, self.advance, clock=steady)
        self.retry.cancel()

    # -- configuration -----------------------------------------------------------------------
    def on_graphs(self, msg):
        """
        Take the switching schedule from the topology manager, once.

        A different schedule later (another run's topology manager in the same domain, a
        restarted one with another file) is rejected and counted: the schedule of a run
        does not change under way.
        """
        if self.schedule is not None:
            if msg.data != self.schedule_text:
                self.rejected_schedules += 1
                self.get_logger().warn('rejected a schedule that replaces the one in force '
                                       '(%d so far)' % self.rejected_schedules)
            return
        try:
            period, graphs = parse_schedule(msg.data)
        except ValueError as exc:
            self.get_logger().error('rejected malformed graph schedule: %s' % exc)
            return
        if self.agent > graphs[0].shape[0]:
            self.get_logger().error('agent_id %d is not in the %d-agent schedule'
                                    % (self.agent, graphs[0].shape[0]))
            return
        self.schedule = (period, graphs)
        self.schedule_text = msg.data
        self.get_logger().info('schedule: %d graphs, period %.3f s' % (len(graphs), period))
        self.advance()

    def on_bounds(self, msg):
        """Warn when a gain does not exceed the leader's declared bound."""
        bounds = labelled_values(msg)
        for gain, bound in names.BOUND_FOR_GAIN.items():
            if bound in bounds and not getattr(self.gains, gain) > bounds[bound]:
                self.get_logger().warn('%s = %g does not exceed the leader bound %s = %g: the '
                                       'estimate will not converge in finite time'
                                       % (gain, getattr(self.gains, gain), bound,
                                          bounds[bound]))

    # -- neighbours --------------------------------------------------------------------------
    def _topic(self, j):
        topic = self._topics.get(j)
        if topic is None:
            topic = self._topics[j] = (names.LEADER_STATE if j == 0
                                       else self.topic_fmt.format(j))
        return topic

    def _graph(self, g):
        """
        Return graph ``g``'s in-neighbours of this agent, (j, weight), and its receivers.

        Computed once per graph: the schedule of a run does not change.

        :returns: (list of (j, weight), list of full node names).
        """
        got = self._graphs.get(g)
        if got is None:
            a = self.schedule[1][g]
            got = self._graphs[g] = (in_neighbours(a, self.agent), [
                self.receiver_fmt.format(i) for i in out_neighbours(a, self.agent)])
        return got

    def _set_neighbours(self, wanted, t_ns):
        for j in [j for j in self.subs if j not in wanted]:
            self.destroy_subscription(self.subs.pop(j))
            self.samples.pop(j, None)
            self.newest.pop(j, None)
            self.unsorted.discard(j)
            self.waits.dropped(j)
        for j in wanted:
            if j not in self.subs:
                self.samples[j] = {}
                self.newest[j] = -1
                self.waits.subscribed(j, t_ns)
                self.subs[j] = self.create_subscription(   # raw: quad_core.cdr reads it
                    JointTrajectory, self._topic(j), self._sample_cb(j), ESTIMATE_QOS, raw=True)

    def _subscribe(self, t_ns):
        """
        Hold the subscriptions the graph of ``t_ns`` needs (and the next one's, ahead).

        :returns: the graph index at ``t_ns``.
        """
        if t_ns == self.subscribed_at:
            return self.subscribed_for[0]       # (held for this period already)
        period, graphs = self.schedule
        g = graph_index(t_ns * 1e-9, period, len(graphs))
        g_next = graph_index(t_ns * 1e-9 + self.ahead_s, period, len(graphs))
        self.subscribed_at = t_ns
        if (g, g_next) != self.subscribed_for:
            self.subscribed_for = (g, g_next)
            self._set_neighbours(sorted({j for j, _ in self._graph(g)[0]} |
                                        {j for j, _ in self._graph(g_next)[0]}), t_ns)
        return g

    def _sample_cb(self, j):
        def cb(msg):
            parsed = reference_values_from_msg(msg)   # (the core takes the values)
            if parsed is None:
                self.rejected += 1
                self.get_logger().warn('rejected malformed sample from node %d (%d so far)'
                                       % (j, self.rejected), throttle_duration_sec=1.0)
                return
            if self.ticks.far_ahead(parsed[0]):
                self.rejected += 1
                self.get_logger().warn('rejected a sample from node %d stamped t=%.3f s, far '
                                       'ahead of the clock (t=%.3f s): another clock (%d so '
                                       'far)' % (j, parsed[0] * 1e-9, self.ticks.last_ns * 1e-9,
                                                 self.rejected), throttle_duration_sec=1.0)
                return
            if self._keep(j, parsed[0], parsed[1]):
                self.waits.sample(j, parsed[0])
                if j in self.silent:
                    self.silent.discard(j)
                    self.get_logger().info('neighbour %d delivers again (t=%.3f s)'
                                           % (j, parsed[0] * 1e-9))
                if self._wait_goes_on(j, parsed[0]):
                    return
                self.quiet.poke()   # (advance checks the wait: no need of the timer)
                self.advance()
        return cb

    def _wait_goes_on(self, j, t_ns):
        """
        Return whether the period waited for still misses another neighbour's sample.

        The last wait (:meth:`_still_waiting`) left the in-neighbours it missed and the
        stamp each one's sample must reach; a sample of ``j`` at ``t_ns`` crosses ``j`` off.
        While another is missing, :meth:`advance` would wait on, so it is not called (the
        wait's limit is still checked by the steady timer, the clock and liveness still call
        it): one step per period instead of one try per sample.
        """
        w = self.waiting
        if w is None or w[0] != self.t_ns:
            return False
        missing = w[1]
        if j in missing and t_ns >= missing[j]:
            del missing[j]
        return bool(missing)

    # -- stepping ----------------------------------------------------------------------------
    def on_clock(self, msg):
        """Take a tick of simulated time."""
        t_ns = stamp_to_ns(msg.clock)
        if not take_tick(self, self.ticks, t_ns):
            return
        self.target_ns = t_ns if self.target_ns is None else max(self.target_ns, t_ns)
        self.quiet.poke()
        self.advance()

    def _publish(self):
        """
        Publish the estimate of ``t_ns`` once the agents that take it subscribe.

        In lock-step the receivers are this agent's out-neighbours in the graph of ``t_ns``
        (:class:`quad_core.receivers.ReceiverGate`); until they subscribe, the sample is
        held (``pending``) and tried again every 2 ms.

        :returns: bool, True when published.
        """
        if self.lockstep and self.receiver_wait_s > 0.0:
            period, graphs = self.schedule
            g = graph_index(self.t_ns * 1e-9, period, len(graphs))
            if not self.gate.ready(self._graph(g)[1]):
                self.pending = True
                if self.retry.is_canceled():
                    self.retry.reset()
                return False
        if not self.retry.is_canceled():
            self.retry.cancel()
        self.pending = False
        est = self.core.est         # (read, not kept: no copy)
        self.pub.publish(reference_bytes(self.t_ns, est, self.frame, self.information))
        if self.published == 0:
            self.get_logger().info('first estimate, t=%.3f s: position %s m, yaw %.6f rad'
                                   % (self.t_ns * 1e-9, [float(e) for e in est.p],
                                      float(est.psi)))
        self.published += 1
        self.diagnostics.tick(self.t_ns)
        return True

    def _health(self):
        counters = {'rejected_samples': self.rejected,
                    'rejected_schedules': self.rejected_schedules, 'late_periods': self.late,
                    'left_out_periods': sum(self.left_out.values()),
                    'link_left_out_periods': self.link_left_out,
                    'graph': (self.graph + 1) if self.graph is not None else 0,
                    'estimates_published': self.published,
                    'estimates_newest_s': (self.t_ns or 0) * 1e-9,
                    'rejected_ticks': self.ticks.rejected,
                    'caught_up_periods': self.caught_up,
                    'unconfirmed_receivers': self.gate.unconfirmed,
                    'receiver_waits': self.gate.waits}
        cond = []
        if self.silent:
            cond.append((WARN, 'neighbour(s) %s silent: not waited for' % sorted(self.silent)))
        return counters, cond

    def advance(self):
        """Step as far as the clock and the neighbours' samples allow."""
        self.waiting = None
        if self.schedule is None or self.target_ns is None:
            return
        if self.t_ns is None:
            self.t_ns = self.target_ns - self.target_ns % self.period_ns
            self.first_ns = self.t_ns
            self._subscribe(self.t_ns)
            self.pending = True
        if self.pending and not self._publish():
            return
        while self.t_ns <= self.target_ns:
            g = self._subscribe(self.t_ns)
            nbrs = self._graph(g)[0]
            if g != self.graph:
                self.get_logger().info('t=%.3f s: graph %d, in-neighbours %s'
                                       % (self.t_ns * 1e-9, g + 1, [j for j, _ in nbrs]))
                self.graph = g
            if self._still_waiting(nbrs):
                return
            self.wait_started = None
            t_s = self.t_ns * 1e-9
            used, ids, stamps = self._inputs(nbrs)
            self.core.step(self.period_ns * 1e-9, self.substeps, used, ids, t_s, stamps)
            self._prune(self.t_ns - 1_000_000_000)
            self.t_ns += self.period_ns
            if not self._publish():
                return

    def _keep(self, j, t_ns, values):
        """
        Keep in-neighbour j's sample of ``t_ns`` (while j is subscribed).

        :returns: bool, False when j is not an in-neighbour held now.
        """
        have = self.samples.get(j)
        if have is None:
            return False
        if t_ns > self.newest[j]:
            self.newest[j] = t_ns
        elif t_ns not in have:
            self.unsorted.add(j)    # (not in stamp order: pruned by a full scan)
        have[t_ns] = values
        return True

    def _prune(self, cutoff_ns):
        """
        Drop the neighbours' samples stamped before ``cutoff_ns``.

        A neighbour's samples are kept in the order they came (a dict), which is stamp order
        unless one came late (then it is in :attr:`unsorted`): the oldest are then the first,
        and dropping them stops at the first one kept, instead of scanning a second of samples
        every period. After a late one, the samples kept are put back in stamp order, once.
        """
        for j, have in self.samples.items():
            if j in self.unsorted:
                kept = sorted((s, v) for s, v in have.items() if s >= cutoff_ns)
                have.clear()
                have.update(kept)
                self.unsorted.discard(j)
            else:
                while have:
                    s = next(iter(have))
                    if s >= cutoff_ns:
                        break
                    del have[s]
            if not have:
                self.newest[j] = -1     # (the newest goes last: none is left)

    def _still_waiting(self, nbrs):
        """
        Return whether to wait on for an in-neighbour's sample of this period (lock-step).

        A neighbour that misses the wait is silent (not waited for until it delivers again);
        a node behind the clock (stopped, cut off) catches up without waiting.

        :param nbrs: the in-neighbours, (j, weight).
        :returns: bool.
        """
        # wait for the neighbours that are neither silent (they missed one wait) nor
        # gone (no publisher left, :mod:`quad_core.liveness`) nor past this period (a
        # newer sample came first: samples come in order, this one never will)
        wanted = {j: self._taken_ns(j) for j, _ in nbrs}
        missing = [j for j, _ in nbrs if wanted[j] is not None
                   and wanted[j] not in self.samples[j]
                   and self.newest[j] < wanted[j]
                   and j not in self.silent and not self.live.dead(self._topic(j))]
        if self.lockstep and self.ticks.behind(self.t_ns):
            # this node was stopped (SIGSTOP) while the others went on: its neighbours'
            # samples of this period are gone; step on without them up to the clock
            self.caught_up += 1
            self.get_logger().warn('t=%.3f s: %.3f s behind the clock (this node was '
                                   'stopped or cut off): catching up without waiting (%d '
                                   'periods so far)' % (self.t_ns * 1e-9, (
                                       self.ticks.last_ns - self.t_ns) * 1e-9,
                                       self.caught_up), throttle_duration_sec=1.0)
            missing = []
        if missing and self.lockstep:
            now = time.monotonic()
            if self.wait_started is None:
                self.wait_started = now
            # (longer for a neighbour subscribed lately: its sender holds the sample
            # until its writer has paired with this subscription, :mod:`.waits`)
            limit = self.waits.limit_s(missing, self.t_ns == self.first_ns)
            if now - self.wait_started < limit:
                self.waiting = (self.t_ns, {j: wanted[j] for j in missing})
                return True
            self.late += 1
            self.silent.update(missing)
            self.get_logger().warn('t=%.3f s: neighbour(s) %s silent after %.1f s wall: '
                                   'not waited for until they deliver again (%d late '
                                   'periods so far)' % (self.t_ns * 1e-9, missing, limit,
                                                        self.late))
        return False

    def _inputs(self, nbrs):
        """
        Return the neighbours' samples of this period (or their newest, within the timeout).

        :param nbrs: the in-neighbours, (j, weight).
        :returns: (list of (weight, sample), their ids, their stamps in s).
        """
        used, ids, stamps = [], [], []
        for j, w in nbrs:
            have, s_ns = self.samples[j], self._taken_ns(j)
            if s_ns is None:
                self.link_left_out += 1     # (the link model's loss: expected, not reported)
                continue
            if s_ns in have:
                used.append((w, have[s_ns]))
                ids.append(j)
                stamps.append(s_ns * 1e-9)
                continue
            older = [s for s in have if s <= s_ns]
            if older and (self.t_ns - max(older)) * 1e-9 <= self.timeout_s:
                # its newest sample, at its own time: the core extrapolates it
                used.append((w, have[max(older)]))
                ids.append(j)
                stamps.append(max(older) * 1e-9)
                continue
            self.left_out[j] = self.left_out.get(j, 0) + 1
            if self.left_out[j] in (1, 100) or self.left_out[j] % 1000 == 0:
                self.get_logger().warn('neighbour %d has no sample within %.2f s of '
                                       't=%.3f s: left out (%d periods so far)'
                                       % (j, self.timeout_s, self.t_ns * 1e-9,
                                          self.left_out[j]))
        return used, ids, stamps

    def destroy_node(self):
        """Log counters, then destroy."""
        self.get_logger().info('final t=%.3f s; rejected samples %d, late periods %d, '
                               'left-out neighbour periods %s'
                               % ((self.t_ns or 0) * 1e-9, self.rejected, self.late,
                                  self.left_out or 0))
        return super().destroy_node()


def main(args=None):
    """Entry point of ``ros2 run quad_estimator estimator_node``."""
    return run_node(EstimatorNode, args)


if __name__ == '__main__':
    raise SystemExit(main())

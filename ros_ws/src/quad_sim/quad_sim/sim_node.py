"""
Simulator node: one 6-DOF quadrotor, stepped by /clock.

Subscribes ``cmd_wrench`` (geometry_msgs/WrenchStamped, force.z = thrust N along body z,
torque = body torque N m) and ``/clock``; publishes ``odom`` (nav_msgs/Odometry, pose in
``world_frame_id`` ENU, twist in the body frame ``quad<id>/base_link``). All names are relative,
so run it in a namespace (``-r __ns:=/quad1``).

Stepping: on each /clock tick the vehicle is integrated with RK4 at ``physics_rate_hz`` up to
the tick, and odometry is published at every multiple of ``1 / publish_rate_hz``. In lock-step
mode (``lockstep: true``) the simulator does not integrate past a published state until it holds
the command computed from that state (stamped with its time), or until ``lockstep_wait_s`` of
wall time has passed (``start_wait_s`` for the first command), which is counted as a late
command. Once its command publisher is gone it does not wait (the failsafe flies); before the
first command it waits even without one, since at start a controller may just not be
discovered yet. Command handling and the failsafe are those of :class:`quad_sim.dynamics`.

Every period flown on a command older than ``late_command_s`` is late (counted; free-running,
where nobody waits, a graph slower than its clock shows so): more than ``overload_fraction`` of
the periods since the last ``/diagnostics`` report is an ERROR, ``cannot keep up with the
clock``. Ticks that never arrive (a leap, or a gap within ``max_tick_jump_s``) are paused over.
"""

import time

from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node

from quad_core import names
from quad_core.cdr import CdrError
from quad_core.diagnostics import Diagnostics
from quad_core.health import ERROR, WARN, LateWindow
from quad_core.liveness import Liveness, full_name
from quad_core.msgs import odometry_bytes, stamp_to_ns, wrench_to_command
from quad_core.node_utils import (ConfigError, declare_param, declare_table, held_publisher,
                                  QuietTimer, run_node, subscribe_clock, take_tick)
from quad_core.qos import COMMAND_QOS, STATE_QOS
from quad_core.ticks import TickFilter

from .params import SIM_PARAMS, sim_table, simulator_from_params


class SimNode(Node):
    """The simulator node; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('sim_node', **kwargs)
        # (the vehicle first: its file gives the defaults of the vehicle's numbers)
        vehicle = declare_param(self, next(q for q in SIM_PARAMS if q.name == 'vehicle'))
        p = declare_table(self, [q for q in sim_table(vehicle) if q.name != 'vehicle'])
        p['vehicle'] = vehicle
        self.sim = simulator_from_params(p, 'parameters')
        self.lockstep = p['lockstep']
        self.lockstep_wait_s = p['lockstep_wait_s']
        self.start_wait_s = p['start_wait_s']
        self.world_frame = p['world_frame_id']
        self.body_frame = names.body_frame(p['quad_id'])
        self.pub_period_ns = int(round(1e9 / p['publish_rate_hz']))
        if self.pub_period_ns % self.sim.dt_ns:
            raise ConfigError('publish_rate_hz must divide physics_rate_hz')
        self.pub = held_publisher(self, Odometry, names.ODOM, STATE_QOS, p)
        self.cmd_sub = self.create_subscription(WrenchStamped, names.CMD_WRENCH, self.on_command,
                                                COMMAND_QOS, raw=True)   # quad_core.cdr
        subscribe_clock(self, self.on_clock)
        # releases lock-step waits once the messages stop (each callback checks them)
        self.quiet = QuietTimer(self, QuietTimer.period_for(self.lockstep_wait_s), self.advance)
        self.ticks = TickFilter(p['max_tick_jump_s'] * 1e9)
        self.target_ns = None
        self.last_pub_ns = None
        self.wait_started = None
        self.late_commands = 0
        self.paused_ns = 0
        self.stepped_on_older = 0
        self.late_ns = int(round(p['late_command_s'] * 1e9))
        self.late = LateWindow(p['overload_fraction'])
        self.controller_name = full_name(self.get_namespace(), 'controller_node')
        self.published = 0
        self.cmd_silent = False
        self.live = Liveness(self, on_change=self.advance)
        self.diagnostics = Diagnostics(self, self._health, warn_on=(
            'rejected_nonfinite', 'older_than_held', 'late_commands', 'rejected_ticks',
            'paused_s'))
        self.last_mode = None
        self.get_logger().info(
            'quad%d: vehicle %s, m=%.4g kg, J=%s, physics %s %.0f Hz, odom %.1f Hz, lockstep=%s'
            % (p['quad_id'], p['vehicle'], p['mass_kg'], p['inertia_kgm2'], p['physics'],
               p['physics_rate_hz'], p['publish_rate_hz'], self.lockstep))
        if self.sim.engine is not None and self.sim.engine.inertia_changed:
            self.get_logger().warn(
                'inertia %s is not a rigid body\'s (an element above the sum of the other two): '
                'MuJoCo flies %s (quad_sim.mujoco_engine.physical_inertia)'
                % (p['inertia_kgm2'], ['%.6g' % j for j in self.sim.engine.inertia]))

    def on_command(self, msg):
        """Validate and hold a command (``msg``: its serialized bytes)."""
        try:
            t_ns, thrust, torque = wrench_to_command(msg)
        except CdrError as exc:
            self.get_logger().error('rejected a command that does not parse: %s' % exc,
                                    throttle_duration_sec=1.0)
            return
        if self.cmd_silent:
            self.cmd_silent = False
            self.get_logger().info('commands again after a silence')
        before = self.sim.stats.rejected_nonfinite, self.sim.stats.clamped_negative_thrust
        old = self.sim.stats.ignored_old
        if not self.sim.set_command(thrust, torque, t_ns):
            if self.sim.stats.ignored_old == old:
                self.get_logger().warn('rejected non-finite command (%d so far)'
                                       % self.sim.stats.rejected_nonfinite)
        elif self.sim.stats.clamped_negative_thrust != before[1]:
            self.get_logger().warn('negative thrust clamped to 0 (%d so far)'
                                   % self.sim.stats.clamped_negative_thrust,
                                   throttle_duration_sec=1.0)
        self.quiet.poke()           # (advance checks the wait: no need of the timer)
        self.advance()

    def on_clock(self, msg):
        """Take a tick of simulated time."""
        t_ns = stamp_to_ns(msg.clock)
        jumps = self.ticks.leaps + self.ticks.gaps
        if not take_tick(self, self.ticks, t_ns):
            return
        if self.ticks.leaps + self.ticks.gaps != jumps and self.target_ns is not None:
            self._pause(t_ns)
        if self.target_ns is None:
            self.sim.t_ns = t_ns
            self.publish()
        self.target_ns = t_ns if self.target_ns is None else max(self.target_ns, t_ns)
        self.quiet.poke()
        self.advance()

    def _pause(self, t_ns):
        """
        Pause over a leap or a gap of the clock (this node was stopped, or its host cut off).

        Whatever the gap's length (a leap beyond ``max_tick_jump_s``, or lost ticks within it,
        :class:`quad_core.ticks.TickFilter`), the instants whose ticks never arrived are not
        flown.

        The vehicle's world stood still while no tick came: its state and the age of its
        held command stay as they were, and it goes on from the publish instant before
        ``t_ns`` (integrating the gap on a held command turned the motors off mid-air).
        """
        gap = self.sim.pause((t_ns - self.pub_period_ns) // self.pub_period_ns
                             * self.pub_period_ns - self.sim.t_ns)
        if gap <= 0:
            return
        self.paused_ns += gap
        self.get_logger().warn('the clock leapt by %.3f s (this node was stopped or cut off): '
                               'paused over the gap, on at t=%.3f s'
                               % (gap * 1e-9, self.sim.t_ns * 1e-9))
        self.wait_started = None
        self.publish()

    def _command_ready(self):
        if not self.lockstep or self.last_pub_ns is None:
            return True
        if self.sim.cmd_t_ns is not None and self.sim.cmd_t_ns >= self.last_pub_ns:
            return True
        if self.cmd_silent:
            return True     # a controller that missed one wait is not waited for again
            #                 until it commands again
        if (self.sim.cmd_t_ns is not None
                and self.live.publishers(names.CMD_WRENCH, self.cmd_sub) == 0):
            return True     # the controller is gone: the failsafe flies (before the first
            #                 command a controller may just not be discovered yet: wait)
        now = time.monotonic()
        if self.wait_started is None:
            self.wait_started = now
        limit = self.lockstep_wait_s if self.sim.cmd_t_ns is not None else self.start_wait_s
        if now - self.wait_started >= limit:
            self.late_commands += 1
            self.cmd_silent = self.sim.cmd_t_ns is not None
            self.get_logger().warn('no command for t=%.3f s after %.1f s wall; stepping on '
                                   '(%d late so far)' % (self.last_pub_ns * 1e-9, limit,
                                                         self.late_commands))
            return True
        return False

    def advance(self):
        """Integrate towards the newest tick, publishing at each publish instant."""
        while self.target_ns is not None and self.sim.t_ns < self.target_ns:
            if not self._command_ready():
                return
            self.wait_started = None
            if (self.last_pub_ns is not None and self.sim.t_ns == self.last_pub_ns
                    and (self.sim.cmd_t_ns is None or self.sim.cmd_t_ns < self.last_pub_ns)):
                self.stepped_on_older += 1
            self._count_period()
            next_pub = (self.sim.t_ns // self.pub_period_ns + 1) * self.pub_period_ns
            self.sim.advance_to(min(next_pub, self.target_ns))
            if self.sim.t_ns % self.pub_period_ns == 0 and self.sim.t_ns != self.last_pub_ns:
                self.publish()
            if self.sim.mode != self.last_mode:
                self.get_logger().info('input mode: %s' % self.sim.mode)
                self.last_mode = self.sim.mode

    def _count_period(self):
        """
        Count the period about to be flown as late when its command is older than the bound.

        Before the first command, and once the controller is known gone (``/graph/gone``:
        the harness's fault, the failsafe flies), periods are not counted.
        """
        cmd = self.sim.cmd_t_ns
        if cmd is None or self.sim.t_ns % self.pub_period_ns \
                or self.controller_name in self.live.gone:
            return
        self.late.count(self.sim.t_ns - cmd > self.late_ns)

    def publish(self):
        """Publish the current state."""
        # (bytes: the message serialized by quad_core.cdr, rclpy sends them as they are)
        # (of the state's 13 floats: no copy of it as a QuadState)
        self.pub.publish(odometry_bytes(self.sim.t_ns, self.sim.x, self.world_frame,
                                        self.body_frame))
        self.published += 1
        self.last_pub_ns = self.sim.t_ns
        self.diagnostics.tick(self.sim.t_ns)

    def _health(self):
        s = self.sim.stats
        counters = {'mode': self.sim.mode, 'commands_accepted': s.accepted,
                    'rejected_nonfinite': s.rejected_nonfinite,
                    'negative_thrust_clamped': s.clamped_negative_thrust,
                    'limit_clamped': s.clamped_limit, 'older_than_held': s.ignored_old,
                    'late_commands': self.late_commands,
                    'periods_on_older_command': self.stepped_on_older,
                    'odometry_published': self.published,
                    'odometry_newest_s': (self.last_pub_ns or 0) * 1e-9,
                    'rejected_ticks': self.ticks.rejected,
                    'paused_s': round(self.paused_ns * 1e-9, 3),
                    'late_command_periods': self.late.late,
                    'periods_flown': self.late.periods}
        cond = [] if self.lockstep else self.late.condition(
            'a command older than %.0f ms' % (self.late_ns * 1e-6))
        if self.sim.mode == 'failsafe_hold':
            cond.append((WARN, 'failsafe: hover thrust held, no fresh command'))
        elif self.sim.mode == 'motors_off':
            cond.append((ERROR, 'failsafe: motors off'))
        if self.cmd_silent:
            cond.append((WARN, 'controller silent: not waited for'))
        return counters, cond

    def destroy_node(self):
        """Log the command counters, then destroy."""
        s = self.sim.stats
        self.get_logger().info(
            'final t=%.3f s; commands accepted %d, rejected non-finite %d, negative thrust '
            'clamped %d, limit clamped %d, older than held %d, late %d, periods stepped on an '
            'older command %d, periods flown on a command older than %.0f ms %d of %d'
            % (self.sim.t, s.accepted, s.rejected_nonfinite, s.clamped_negative_thrust,
               s.clamped_limit, s.ignored_old, self.late_commands, self.stepped_on_older,
               self.late_ns * 1e-6, self.late.late, self.late.periods))
        return super().destroy_node()


def main(args=None):
    """Entry point of ``ros2 run quad_sim sim_node``."""
    return run_node(SimNode, args)


if __name__ == '__main__':
    raise SystemExit(main())

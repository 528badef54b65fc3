# Copyright 2026 swarm_clf developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""cmd_vel_adapter: each robot's mode bit as velocity commands for a real base.

Subscribes to ``<prefix>_<i>/mode`` (std_msgs/Bool, true = mode 1) and publishes on
``<prefix>_<i>/cmd_vel`` geometry_msgs/TwistStamped (what Jazzy's diff_drive_controller
takes; stamped with the node's ROS time) or, with ``message_type:=twist``, Twist:
linear.x = v = (v_r + v_l) / 2 and angular.z = omega = (v_r - v_l) / d_iw of the mode's
wheel speeds (`swarm_robots.twist`). A bit is sent on as it arrives, and every robot's
command again every ``publish_period``; a robot whose bit has not arrived for
``bit_timeout`` (or never did) gets a zero twist, and so does every robot when the node
stops (SIGINT, SIGTERM).

Its health is on ``/diagnostics`` (`swarm_ros.diagnostics`, task ``commands``): the rate
of the re-sending ticks and how late each comes (late beyond one ``publish_period``), and
the robots without a bit (WARN while a robot that had bits has lost them).
"""

from __future__ import annotations

import re
import sys
import time

from geometry_msgs.msg import Twist, TwistStamped
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from std_msgs.msg import Bool
from swarm_core.health import Level
from swarm_core.params import SwarmClfError
from swarm_robots.specs import node_specs
from swarm_robots.twist import commands, twist_table
from swarm_ros import topics
from swarm_ros.diagnostics import NodeHealth
from swarm_ros.node_base import SwarmNode
from swarm_ros.node_main import run_node
from swarm_ros.qos import COMMAND_QOS, DATA_QOS
from swarm_ros.wiring import robot_params

NODE_NAME = 'cmd_vel_adapter'

#: Command message types: ``message_type`` -> class.
MESSAGE_TYPES = {'twist_stamped': TwistStamped, 'twist': Twist}

_RELATIVE_NAME = re.compile(r'[A-Za-z][A-Za-z0-9_]*(/[A-Za-z][A-Za-z0-9_]*)*')


def cmd_vel_topic(index: int, prefix: str = topics.DEFAULT_PREFIX,
                  name: str = 'cmd_vel') -> str:
    """Return robot `index`'s command topic: its mode topic's namespace, then `name`.

    Raises:
        SwarmClfError: `name` is not a relative ROS name (e.g. ``cmd_vel``).

    """
    if not isinstance(name, str) or not _RELATIVE_NAME.fullmatch(name) or '__' in name:
        raise SwarmClfError('cmd_vel_topic', name, 'a relative ROS name such as cmd_vel or '
                            'diff_drive_controller/cmd_vel')
    return f'{topics.mode_topic(index, prefix).rsplit("/", 1)[0]}/{name}'


def command_table(values: dict) -> np.ndarray:
    """Return the (N, 2, 2) command table of a full set of parameter values.

    Raises:
        SwarmClfError: A value, or a combination of values, is not allowed.

    """
    n = values['num_robots']
    flat = np.asarray(values['robot_wheel_speeds'], dtype=float)
    wheel = None
    if flat.size:
        if flat.size != 4 * n:
            raise SwarmClfError(
                f'parameter robot_wheel_speeds has {flat.size} values: need 4 * num_robots '
                f'= {4 * n} ([v_r0, v_l0, v_r1, v_l1] per robot), or none')
        wheel = flat.reshape(n, 4)
    return twist_table(robot_params(values), n, wheel, max_v=values['max_linear_speed'],
                       max_omega=values['max_angular_speed'], mode=values['limit_mode'])


class CmdVelAdapter(SwarmNode):
    """Mode bits to velocity commands; see the module docstring."""

    def __init__(self, **kwargs) -> None:
        super().__init__(NODE_NAME, **kwargs)
        try:
            self._setup()
        except Exception:
            # A node that cannot start leaves nothing behind in its process. (Not on a
            # signal: the process ends, and destroying thousands of entities takes long.)
            self.destroy_node()
            raise

    def _setup(self) -> None:
        v = self.take_parameters(node_specs(NODE_NAME))
        n, prefix = self.num_robots, self.prefix
        self._msg_type = MESSAGE_TYPES[v['message_type']]
        self.modes = np.zeros(n, dtype=bool)
        self.last_bit = np.full(n, np.nan)
        self._live = np.zeros(n, dtype=bool)
        self._lost = np.zeros(n, dtype=bool)
        self.closed = False
        self._pubs = [self.create_publisher(
            self._msg_type, cmd_vel_topic(i, prefix, v['cmd_vel_topic']), COMMAND_QOS)
            for i in range(n)]
        self._subs = [self.create_subscription(
            Bool, topics.mode_topic(i, prefix), self._bit_callback(i), DATA_QOS)
            for i in range(n)]
        self._timer = self.create_timer(v['publish_period'], self._tick,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.health = NodeHealth(self, 'commands', v['publish_period'])
        self._last_tick: float | None = None
        self.get_logger().info(
            f'{n} robots: {topics.mode_topic(0, prefix)} ... -> '
            f'{self._pubs[0].topic_name} ... ({v["message_type"]}), every '
            f'{v["publish_period"]} s, zero after {v["bit_timeout"]} s without a bit')

    def _apply(self, candidate: dict) -> None:
        """Validate and take a full set of parameter values (start-up or runtime)."""
        self.table = command_table(candidate)
        self._describe(candidate)

    def _describe(self, values: dict) -> None:
        """Log the commands of each mode, and warn where a limit changed them."""
        plain = command_table({**values, 'max_linear_speed': 0.0, 'max_angular_speed': 0.0})
        rows = ', '.join(f'mode {m}: v = {self.table[0, m, 0]:.4g} m/s, omega = '
                         f'{self.table[0, m, 1]:.4g} rad/s' for m in (0, 1))
        self.get_logger().info(f'robot 0 {rows}' + (
            '' if not values['robot_wheel_speeds'] else ' (per-robot wheel speeds)'))
        changed = np.flatnonzero((plain != self.table).any(axis=(1, 2)))
        if changed.size:
            i = int(changed[0])
            bounds = ', '.join(f'|{name}| <= {values[key]:g} {unit}' for name, key, unit in (
                ('v', 'max_linear_speed', 'm/s'), ('omega', 'max_angular_speed', 'rad/s'))
                if values[key] > 0.0)
            self.get_logger().warn(
                f'the platform limits ({bounds}, {values["limit_mode"]}) change the commands '
                f'of {changed.size} robots, e.g. robot {i} from {plain[i].tolist()} to '
                f'{self.table[i].tolist()} (v, omega per mode): they move slower than the '
                "controller's model assumes")

    def _bit_callback(self, index: int):
        def callback(msg: Bool) -> None:
            if self.closed:
                return
            self.modes[index] = bool(msg.data)
            self.last_bit[index] = time.monotonic()
            self._send(index, *self.table[index, int(self.modes[index])])
        return callback

    def _tick(self) -> None:
        if self.closed:
            return
        now = time.monotonic()
        period = self._values['publish_period']
        # How late this tick is against the one before it: a stalled process shows here.
        self.health.step(0.0 if self._last_tick is None else now - self._last_tick - period)
        self._last_tick = now
        twists, live = commands(self.table, self.modes, self.last_bit, now,
                                self._values['bit_timeout'])
        lost = np.flatnonzero(self._live & ~live)
        if lost.size:
            self.get_logger().warn(
                f'no mode bit for {self._values["bit_timeout"]} s from robots '
                f'{lost.tolist()}: zero twist until their next bit')
        back = np.flatnonzero(self._lost & live)
        if back.size:
            self.get_logger().info(f'robots {back.tolist()} have mode bits again')
        self._lost = (self._lost | (self._live & ~live)) & ~live
        self._live = live
        lost_count = int(np.count_nonzero(self._lost))
        self.health.note('robots without a bit', int(np.count_nonzero(~live)),
                         Level.WARN if lost_count else Level.OK,
                         f'{lost_count} robots lost their mode bits (zero twist)')
        for i, (v, omega) in enumerate(twists):
            self._send(i, v, omega)

    def _send(self, index: int, v: float, omega: float) -> None:
        msg = self._msg_type()
        twist = msg
        if self._msg_type is TwistStamped:
            msg.header.stamp = self.get_clock().now().to_msg()
            msg.header.frame_id = self._values['frame_id']
            twist = msg.twist
        twist.linear.x = float(v)
        twist.angular.z = float(omega)
        self._pubs[index].publish(msg)

    def close(self, ack_timeout: float = 1.0) -> None:
        """Stop every robot: a zero twist each, waited for until acknowledged.

        Called by `swarm_ros.node_main.run_node` before the node is destroyed; from then
        on bits are ignored and nothing else is sent.

        Args:
            ack_timeout: Longest wait, in all, for the reliable subscribers to
                acknowledge the zero twists [s].

        """
        if self.closed:
            return
        self.closed = True
        self._timer.cancel()
        if not self.context.ok():
            return
        for i in range(len(self._pubs)):
            self._send(i, 0.0, 0.0)
        end = time.monotonic() + ack_timeout
        acked = all(pub.wait_for_all_acked(Duration(seconds=max(0.0, end - time.monotonic())))
                    for pub in self._pubs)
        self.get_logger().info('stopped: zero twist sent to every robot'
                               + ('' if acked else ' (not acknowledged by every subscriber)'))


def main(args=None) -> int:
    """Entry point of ``ros2 run swarm_robots cmd_vel_adapter``."""
    return run_node(CmdVelAdapter, package='swarm_robots', name=NODE_NAME, doc=__doc__,
                    specs=node_specs(NODE_NAME), args=args)


if __name__ == '__main__':
    sys.exit(main())

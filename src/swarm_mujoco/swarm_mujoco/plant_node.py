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

"""mujoco_plant: the swarm on MuJoCo physics as the plant of the swarm graph.

In place of simulator_node, with its topics, its three transports and its lockstep and
realtime protocol (`swarm_ros.plant.PlantNode`): it publishes every robot's pose and
holds the latest bit of each robot over each period, as the wheel speeds of its mode
(the robot model's (v_r0, v_l0) or (v_r1, v_l1)) set on the two wheel servos of a
physical robot (`swarm_mujoco.model`: disc body, wheels that can slip, casters, torque
limits, contacts between robots). Lockstep runs are deterministic: the same seed gives
the same poses, bit for bit.

Poses are those of the free joints, optionally as a motion-capture system gives them:
``pose_latency`` periods late (the first steps repeat the initial poses) and with
uniform noise bounded by ``pose_noise_xy`` and ``pose_noise_theta`` (from the seed; the
poses of step 0 are exact; `swarm_mujoco.mocap`). The physical contacts between robot
discs (pairs, count, first time) are in ``/swarm/simulator_info`` under
``mujoco.contacts``: the description is published again when they change, at most once
per simulated second, and at the end.
With ``pose_qos`` sensor the poses go out best effort (`swarm_ros.qos.SENSOR_DATA_QOS`),
as a motion-capture driver's: subscribers with pose_qos sensor take them, reliable ones do
not match; realtime only, since lockstep must not drop a pose.

With ``odometry``, each robot's wheel odometry goes out every period as nav_msgs/Odometry
on ``<prefix>_<i>/odom``: its wheel encoders (the hinge angles) integrated with the
unicycle model from its initial pose (`swarm_mujoco.odometry`), the twist its mean wheel
speeds over the period. It drifts from the true pose as the wheels slip. Frame ``odom``
(the world frame at step 0), child ``<prefix>_<i>/base_link``, the poses' QoS; stamped as
the poses of step k + 1 in lockstep ((k + 1) T), in realtime with the node's time once
the period's physics is done.

With ``command_input`` cmd_vel, each robot's wheels follow its latest
geometry_msgs/TwistStamped on ``<prefix>_<i>/cmd_vel`` (linear.x = v, angular.z =
omega, as cmd_vel_adapter sends them: v_r, v_l = v +- omega d_iw / 2), so the real
robots' path runs closed loop on the physics: controller -> cmd_vel_adapter -> physics
-> poses. The bits still pace the protocol. In lockstep a command that arrives after the
bit it answers acts one period late, so such runs are not bit for bit reproducible;
realtime is the natural timing of this path.
"""

from __future__ import annotations

import sys
from typing import Callable

from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.publisher import Publisher
from rclpy.qos import QoSProfile
from swarm_core.geometry import yaw_to_quaternion
from swarm_core.initial import random_poses
from swarm_core.params import SwarmClfError
from swarm_mujoco.mismatch import declared_pose_error
from swarm_mujoco.mocap import Mocap
from swarm_mujoco.model import MujocoSwarm, Physics
from swarm_mujoco.odometry import WheelOdometry
from swarm_mujoco.specs import NODE_NAME, PHYSICS, SPECS
from swarm_ros import topics
from swarm_ros.messages import time_from_ns
from swarm_ros.node_main import run_node
from swarm_ros.plant import PlantNode
from swarm_ros.qos import COMMAND_QOS, DATA_QOS, SENSOR_DATA_QOS


def cmd_vel_topic(index: int, prefix: str = topics.DEFAULT_PREFIX) -> str:
    """Return robot `index`'s velocity command topic, ``<prefix>_<i>/cmd_vel``."""
    return f'{topics.mode_topic(index, prefix).rsplit("/", 1)[0]}/cmd_vel'


def odom_topic(index: int, prefix: str = topics.DEFAULT_PREFIX) -> str:
    """Return robot `index`'s wheel odometry topic, ``<prefix>_<i>/odom``."""
    return f'{topics.mode_topic(index, prefix).rsplit("/", 1)[0]}/odom'


#: frame_id of the odometry (the world frame at step 0, where odometry starts).
ODOM_FRAME = 'odom'


def base_frame(index: int, prefix: str = topics.DEFAULT_PREFIX) -> str:
    """Return robot `index`'s body frame, ``<prefix>_<i>/base_link`` (the child frame)."""
    return f'{prefix}_{index}/base_link'


class MujocoPlantNode(PlantNode):
    """The swarm on MuJoCo as the plant; see the module docstring.

    Attributes:
        physics: The pure plant (`swarm_mujoco.model.MujocoSwarm`).
        true_poses: (N, 3) poses of the physics at step k (what `poses` would be without
            latency and noise).
        mocap: What turns `true_poses` into `poses` (`swarm_mujoco.mocap.Mocap`).
        odometry: The wheel odometry (`swarm_mujoco.odometry.WheelOdometry`), or None
            without parameter odometry.

    """

    def __init__(self, **kwargs) -> None:
        """Declare the parameters, build the physics at the initial poses, start."""
        super().__init__(NODE_NAME, SPECS, **kwargs)
        v = self._values
        phys = Physics(**{name: float(v[name]) for name in PHYSICS})
        self.physics = MujocoSwarm(self.poses, self.params, phys)
        self.true_poses = self.physics.poses
        self.mocap = Mocap(int(v['pose_latency']), float(v['pose_noise_xy']),
                           float(v['pose_noise_theta']), int(v['seed']))
        self.mocap.start(self.true_poses)
        self._reported = self.physics.contacts.count
        self._reported_at = 0
        #: command_input cmd_vel: each robot's latest (v [m/s], omega [rad/s]).
        self.commands = np.zeros((self.physics.n, 2))
        prefix = topics.check_prefix(v['robot_prefix'])
        self.odometry: WheelOdometry | None = None
        self._odom_pubs: list[Publisher] = []
        if v['odometry']:
            self.odometry = WheelOdometry(self.true_poses, self.physics.wheel_angles(),
                                          phys.wheel_radius, self.params.d_iw)
            self._odom_pubs = [self.create_publisher(Odometry, odom_topic(i, prefix),
                                                     self.pose_qos())
                               for i in range(self.physics.n)]
        if v['command_input'] == 'cmd_vel':
            for i in range(self.physics.n):
                self.create_subscription(TwistStamped, cmd_vel_topic(i, prefix),
                                         self._command(i), COMMAND_QOS)
        top = max(abs(self.params.v_r0), abs(self.params.v_l0), abs(self.params.v_r1),
                  abs(self.params.v_l1)) / phys.wheel_radius
        if top > phys.max_wheel_speed:
            self.get_logger().warn(
                f'the modes ask for {top:.4g} rad/s, beyond max_wheel_speed = '
                f'{phys.max_wheel_speed} rad/s: the wheels are cut to it')
        self.start()
        self.get_logger().info(
            f'{v["num_robots"]} robots on MuJoCo, {v["timing_mode"]}, '
            f'{self.physics.substeps} physics steps of '
            f'{self.physics.model.opt.timestep * 1e3:.4g} ms per period, latency '
            f'{v["pose_latency"]} periods, noise {v["pose_noise_xy"]} m / '
            f'{v["pose_noise_theta"]} rad, pose_qos {v["pose_qos"]}'
            f'{", odometry" if self.odometry else ""}, duration {v["duration"]} s')

    def pose_qos(self) -> QoSProfile:
        """Return the poses' QoS: DATA_QOS, or SENSOR_DATA_QOS with pose_qos sensor.

        Raises:
            SwarmClfError: pose_qos sensor in lockstep, which must not drop a pose.

        """
        if self._values['pose_qos'] != 'sensor':
            return DATA_QOS
        if self.lockstep:
            raise SwarmClfError(
                'pose_qos', 'sensor', "'reliable' with timing_mode lockstep (lockstep must "
                'not drop a pose; sensor, best effort, needs timing_mode realtime)')
        return SENSOR_DATA_QOS

    def random_initial_poses(self, n: int) -> np.ndarray:
        """Return poses uniform in the arena_width x arena_height rectangle, from the seed."""
        v = self._values
        return random_poses(n, seed=v['seed'], width=v['arena_width'],
                            height=v['arena_height'], params=self.params)

    def _command(self, index: int) -> Callable[[TwistStamped], None]:
        def callback(msg: TwistStamped) -> None:
            self.commands[index] = msg.twist.linear.x, msg.twist.angular.z
        return callback

    def advance(self, modes: np.ndarray) -> np.ndarray:
        """Hold `modes` (or the commands) over one period of physics; return the poses."""
        if self._values['command_input'] == 'cmd_vel':
            forward, omega = self.commands[:, 0], self.commands[:, 1]
            half = 0.5 * self.params.d_iw * omega
            self.true_poses = self.physics.drive(forward + half, forward - half)
        else:
            self.true_poses = self.physics.apply(modes)
        if self.odometry is not None:
            self._publish_odometry(self.odometry)
        measured = self.mocap.measure(self.true_poses)
        contacts = self.physics.contacts
        every = max(1, int(round(1.0 / self.params.T)))
        final = self.final_step is not None and self.k + 1 >= self.final_step
        if contacts.count != self._reported:
            self.get_logger().warn(
                f'step {self.k}: {contacts.count} contacts between robots so far (pairs '
                f'{sorted(contacts.pairs)[:5]})', throttle_duration_sec=5.0)
        if final or (contacts.count != self._reported
                     and self.k + 1 - self._reported_at >= every):
            self._reported, self._reported_at = contacts.count, self.k + 1
            self.publish_info()
        return measured

    def _publish_odometry(self, odometry: WheelOdometry) -> None:
        """Take the encoders of the period just held; publish each robot's odometry."""
        poses = odometry.update(self.physics.wheel_angles(), self.params.T)
        # Stamped as the poses of step k + 1 (lockstep: (k + 1) T; realtime: now).
        t_ns = ((self.k + 1) * self.period_ns if self.lockstep
                else self.get_clock().now().nanoseconds)
        stamp = time_from_ns(t_ns)
        _, _, qz, qw = yaw_to_quaternion(poses[:, 2])
        prefix = self._values['robot_prefix']
        for i, pub in enumerate(self._odom_pubs):
            msg = Odometry()
            msg.header.stamp = stamp
            msg.header.frame_id = ODOM_FRAME
            msg.child_frame_id = base_frame(i, prefix)
            msg.pose.pose.position.x = float(poses[i, 0])
            msg.pose.pose.position.y = float(poses[i, 1])
            msg.pose.pose.orientation.z = float(qz[i])
            msg.pose.pose.orientation.w = float(qw[i])
            msg.twist.twist.linear.x = float(odometry.twist[i, 0])
            msg.twist.twist.angular.z = float(odometry.twist[i, 1])
            pub.publish(msg)

    def extra_info(self) -> dict:
        """Return the arena, the physical constants and the contacts so far."""
        v = self._values
        physics = self.physics
        return {
            'plant': 'mujoco',
            'arena': [v['arena_width'], v['arena_height']],
            'mujoco': {
                'physics': {name: v[name] for name in PHYSICS},
                'substeps': physics.substeps,
                'timestep': physics.model.opt.timestep,
                'command_input': v['command_input'],
                'pose_latency': v['pose_latency'], 'pose_noise_xy': v['pose_noise_xy'],
                'pose_noise_theta': v['pose_noise_theta'], 'pose_qos': v['pose_qos'],
                'odometry': v['odometry'],
                'declared_pose_error': declared_pose_error(
                    self.params, int(v['pose_latency']), float(v['pose_noise_xy']),
                    float(v['pose_noise_theta'])),
                # The bound for a controller that brings the poses forward
                # (plant_latency = pose_latency).
                'declared_pose_error_compensated': declared_pose_error(
                    self.params, int(v['pose_latency']), float(v['pose_noise_xy']),
                    float(v['pose_noise_theta']), compensated=True),
                'contacts': physics.contacts.as_dict(),
            },
        }

    def finish(self) -> None:
        """Log the contacts of the run."""
        super().finish()
        c = self.physics.contacts
        if c.count:
            self.get_logger().warn(
                f'{c.count} contacts between robots ({len(c.pairs)} pairs, first at '
                f'{c.first_time:.3f} s)')
        else:
            self.get_logger().info('no contact between robots')


def main(args=None) -> int:
    """Entry point of ``ros2 run swarm_mujoco mujoco_plant``."""
    return run_node(MujocoPlantNode, package='swarm_mujoco', name=NODE_NAME,
                    doc=__doc__, specs=SPECS, args=args)


if __name__ == '__main__':
    sys.exit(main())

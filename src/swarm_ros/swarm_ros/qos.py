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

"""Named QoS profiles of the swarm graph, and why each is chosen."""

from __future__ import annotations

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: Poses, mode bits, switching strings and metrics, for publishers and subscribers alike.
#: Reliable with KEEP_ALL history: in lockstep the simulator bursts as fast as the CPU
#: allows, and a bag must hold exactly what was published, so no sample may be dropped
#: before every reader has it (a slow reader back-pressures instead). On live robots the
#: rate is only 1/T, so the queue stays short. A reliable subscription matches reliable
#: publishers only.
DATA_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_ALL,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

#: /clock, as rclpy's TimeSource expects it (depth 1: only the latest time matters).
CLOCK_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
)

#: /swarm/simulator_info: latched (transient local, depth 1), so a recorder that starts
#: after the simulator still receives the run's description.
INFO_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)


#: Pose subscriptions to real localisation (motion capture, odometry): best effort, so a
#: sensor-data publisher (rclpy's qos_profile_sensor_data, best effort, as many
#: motion-capture and odometry drivers offer) matches as well as a reliable one (a
#: reliable offer satisfies a best-effort request; a reliable request matches reliable
#: offers only); volatile, which every durability satisfies; keep last 10, since only a
#: robot's newest pose counts once poses arrive faster than they are taken. Not for
#: lockstep, where no pose may be dropped (DATA_QOS).
SENSOR_POSE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)

#: Poses (and odometry) a plant publishes as a motion-capture or odometry driver does
#: (mujoco_plant's pose_qos sensor): rclpy's qos_profile_sensor_data (best effort,
#: volatile, keep last 5), so a late pose is dropped rather than resent. SENSOR_POSE_QOS
#: subscriptions take it; DATA_QOS ones (reliable) do not match it. Realtime only.
SENSOR_DATA_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=5,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)

#: Velocity commands to a robot's base (/<prefix>_<i>/cmd_vel): reliable, which both
#: reliable subscribers (ros2_control's diff_drive_controller takes the system default,
#: reliable) and best-effort ones match, and which lets the last zero command be
#: acknowledged before a node exits; keep last 1, since only the newest command counts.
COMMAND_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)


def rosbag2_offered_qos(profile: QoSProfile) -> str:
    """Return `profile` as rosbag2 (Jazzy, metadata version 9) records offered QoS.

    A YAML list with one mapping of history, depth, reliability, durability, deadline,
    lifespan, liveliness, liveliness_lease_duration and avoid_ros_namespace_conventions;
    policies as their lowercase names (rclpy's ``short_key``), durations as {sec, nsec}.
    """
    def duration(value: Duration) -> str:
        sec, nsec = divmod(int(value.nanoseconds), 1_000_000_000)
        return f'{{sec: {sec}, nsec: {nsec}}}'

    return (f'- history: {profile.history.short_key}\n'
            f'  depth: {int(profile.depth)}\n'
            f'  reliability: {profile.reliability.short_key}\n'
            f'  durability: {profile.durability.short_key}\n'
            f'  deadline: {duration(profile.deadline)}\n'
            f'  lifespan: {duration(profile.lifespan)}\n'
            f'  liveliness: {profile.liveliness.short_key}\n'
            f'  liveliness_lease_duration: {duration(profile.liveliness_lease_duration)}\n'
            f'  avoid_ros_namespace_conventions: '
            f'{"true" if profile.avoid_ros_namespace_conventions else "false"}')

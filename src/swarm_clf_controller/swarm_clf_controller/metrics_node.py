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

"""metrics_node: per-step swarm metrics, and the recorder of the run's MCAP bag.

At every step the controller decided (its switching string, and the poses of that stamp
of every robot it did not list as stale) it computes kappa, delta, delta~, eta (against
delta*(N)), V, V-dot under the applied string, the minimum distance and the collision
count, and publishes them on ``/swarm/metrics``. It records every pose, mode bit,
switching string, metrics message and the simulator's description to a rosbag2 bag in
MCAP storage under ``<bag_dir>/<run_name>/``, taking raw CDR from raw subscriptions and
writing it with rosbags. Each message is stored at its header stamp (messages without a
header: at the newest stamp seen), so a lockstep bag's timing is exactly the simulated
time. SIGINT or SIGTERM close the bag cleanly (with its metadata.yaml).
"""

from __future__ import annotations

import json
import os
import sys
import time

from geometry_msgs.msg import PoseStamped
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Bool, String
from swarm_clf_controller.bag_io import BagWriter, decode_pose_cdr
from swarm_clf_controller.control_params import control_config, CONTROL_SPECS
from swarm_clf_controller.metrics import compute_metrics
from swarm_clf_controller.packing import delta_star
from swarm_clf_controller.strategies import decide
from swarm_interfaces.msg import SwarmMetrics, SwitchingString
from swarm_kinematic_sim import topics
from swarm_kinematic_sim.geometry import pose_error
from swarm_kinematic_sim.messages import ns_from_time, poses_from_fields, time_from_ns
from swarm_kinematic_sim.node_main import run_node
from swarm_kinematic_sim.qos import DATA_QOS, INFO_QOS
from swarm_kinematic_sim.ros_params import (declare, install_guard, Spec, swarm_param_specs,
                                            SWARM_SPECS)

NODE_SPECS = {
    **SWARM_SPECS,
    **CONTROL_SPECS,
    'record': Spec(True, 'Record the run to a bag', read_only=True),
    'bag_dir': Spec('bags', 'Folder of the bags [path]', read_only=True),
    'run_name': Spec('', 'Name of the bag folder; empty: run_<date>_<time>', read_only=True),
    'stop_after': Spec(0.0, 'Close the bag and exit once metrics of this stamp are written '
                       '[s]; 0 = run until stopped', 0.0, 1e7),
}


#: Stamps whose poses wait for a decision, at most (a few seconds of steps).
MAX_PENDING = 256


class MetricsNode(Node):
    """Metrics and recorder; see the module docstring."""

    def __init__(self, **kwargs) -> None:
        super().__init__('metrics_node', **kwargs)
        self._specs = {**swarm_param_specs(), **NODE_SPECS}
        self._values = declare(self, self._specs)
        self._apply(self._values)
        install_guard(self, self._specs, self._values, self._apply)
        v = self._values
        n = self.num_robots = v['num_robots']
        prefix = topics.check_prefix(v['robot_prefix'])
        self.delta_star = delta_star(n)
        self._rows: dict[int, dict[int, np.ndarray]] = {}
        self._strings: dict[int, tuple[SwitchingString, float]] = {}
        self.last_stamp_ns = 0
        self.written_stamp_ns = -1
        self.metrics_count = 0
        self.last_metrics: SwarmMetrics | None = None
        self.done = False
        self._metrics_pub = self.create_publisher(SwarmMetrics, topics.METRICS_TOPIC, DATA_QOS)
        self.bag = None
        self.bag_path = None
        if v['record']:
            name = v['run_name'] or time.strftime('run_%Y%m%d_%H%M%S')
            self.bag_path = os.path.join(v['bag_dir'], name)
            self.bag = BagWriter(self.bag_path, run_info=self.run_info())
            self.bag.add_topic(topics.METRICS_TOPIC, topics.METRICS_TYPE)
        self._subs = []
        for i in range(n):
            self._raw(topics.pose_topic(i, prefix), topics.POSE_TYPE, self._on_pose(i))
            self._raw(topics.mode_topic(i, prefix), topics.MODE_TYPE, None)
        self._raw(topics.SWITCHING_STRING_TOPIC, topics.SWITCHING_STRING_TYPE,
                  self._on_string)
        self._raw(topics.SIMULATOR_INFO_TOPIC, topics.SIMULATOR_INFO_TYPE, self._on_info,
                  INFO_QOS)
        self._timer = self.create_timer(min(0.05, v['pose_timeout'] / 2), self._expire,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'{n} robots, delta*({n}) = {self.delta_star:.4f}, recording to '
            f'{self.bag_path or "(not recording)"}')

    def run_info(self) -> dict:
        """Return what this node knows of the run, stored in the bag's metadata."""
        v = self._values
        return {
            'num_robots': v['num_robots'], 'robot_prefix': v['robot_prefix'],
            'strategy': v['strategy'], 'parameters': self.params.to_dict(),
            'target': None if self.target is None else self.target.tolist(),
            'delta_star': delta_star(v['num_robots']), 'recorder': 'metrics_node',
        }

    def _apply(self, candidate: dict) -> None:
        self.params, self.strategy, self.target = control_config(candidate)

    def _raw(self, topic: str, msgtype: str, handler, qos=DATA_QOS) -> None:
        """Subscribe raw to `topic`, record every message, then hand it to `handler`.

        `handler(data)` decodes what it needs and returns the message's stamp [ns] (or
        None when it has none); a message without a stamp is stored at the newest stamp
        seen. Whatever arrives is recorded, even if it cannot be decoded.
        """
        if self.bag is not None:
            self.bag.add_topic(topic, msgtype)
        msg_class = {topics.POSE_TYPE: PoseStamped, topics.MODE_TYPE: Bool,
                     topics.SIMULATOR_INFO_TYPE: String,
                     topics.SWITCHING_STRING_TYPE: SwitchingString}[msgtype]

        def callback(data: bytes) -> None:
            stamp = None
            if handler is not None:
                try:
                    stamp = handler(data)
                except Exception as exc:  # noqa: BLE001 - a foreign payload must not kill us
                    self.get_logger().warn(f'undecodable message on {topic}: {exc!r}',
                                           throttle_duration_sec=2.0)
            if stamp is None:
                stamp = self.last_stamp_ns
            else:
                stamp = max(0, stamp)
                self.last_stamp_ns = max(self.last_stamp_ns, stamp)
            if self.bag is not None:
                self.bag.write(topic, stamp, bytes(data))

        self._subs.append(self.create_subscription(msg_class, topic, callback, qos, raw=True))

    def _on_pose(self, index: int):
        def handler(data: bytes) -> int:
            decoded = decode_pose_cdr(data)  # fast path: plain little-endian CDR
            if decoded is None:
                msg = deserialize_message(data, PoseStamped)
                p, q = msg.pose.position, msg.pose.orientation
                decoded = ns_from_time(msg.header.stamp), (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
            stamp_ns, values = decoded
            if pose_error(*values) is not None:
                return stamp_ns  # recorded as received; the controller warns about it
            if stamp_ns > self.written_stamp_ns:  # else: resent or late, step done
                x, y, _z, qx, qy, qz, qw = values
                self._rows.setdefault(stamp_ns, {})[index] = np.array([x, y, qx, qy, qz, qw])
                self._try_publish(stamp_ns)
            return stamp_ns
        return handler

    def _on_info(self, data: bytes) -> None:
        """Add the simulator's seed, duration and timing to the bag's metadata."""
        info = json.loads(deserialize_message(data, String).data)
        if self.bag is not None and isinstance(info, dict):
            keep = ('seed', 'duration', 'timing', 'arena', 'explicit_initial_poses')
            self.bag.update_run_info({k: info[k] for k in keep if k in info})

    def _on_string(self, data: bytes) -> int | None:
        msg = deserialize_message(data, SwitchingString)
        stamp = ns_from_time(msg.header.stamp)
        jump = int(round(self._values['max_stamp_jump'] * 1e9))
        if len(msg.modes) != self.num_robots:
            self.get_logger().warn(
                f'ignored a switching string of {len(msg.modes)} bits (num_robots = '
                f'{self.num_robots})', throttle_duration_sec=5.0)
        elif self.written_stamp_ns >= 0 and stamp > self.written_stamp_ns + jump:
            self.get_logger().warn(
                f'ignored a switching string stamped {stamp} ns, more than max_stamp_jump '
                f'after the last step {self.written_stamp_ns} ns', throttle_duration_sec=5.0)
            return None
        elif stamp > self.written_stamp_ns:
            self._strings[stamp] = (msg, time.monotonic())
            self._try_publish(stamp)
        return stamp

    def _try_publish(self, stamp_ns: int, *, force: bool = False) -> None:
        """Publish the metrics of `stamp_ns` once its decision and poses are in."""
        entry = self._strings.get(stamp_ns)
        if entry is None:
            return
        string = entry[0]
        rows = self._rows.get(stamp_ns, {})
        stale = {int(i) for i in string.stale}
        wanted = [i for i in range(self.num_robots) if i not in stale]
        if not force and not all(i in rows for i in wanted):
            return
        present = np.array([i for i in wanted if i in rows], dtype=np.int64)
        if present.size < 2:
            # Not a step (a lone robot, or a bad clock): nothing to measure, no advance.
            self._strings.pop(stamp_ns, None)
            self._rows.pop(stamp_ns, None)
            return
        self._rows = {s: r for s, r in self._rows.items() if s > stamp_ns}
        self._strings = {s: e for s, e in self._strings.items() if s > stamp_ns}
        fields = (np.stack([rows[int(i)] for i in present]) if present.size
                  else np.zeros((0, 6)))
        self.publish_metrics(stamp_ns, present, fields, np.asarray(string.modes, dtype=bool))

    def _expire(self) -> None:
        """Publish decisions whose poses did not all arrive within pose_timeout.

        Also bounds what waits: poses of at most the newest MAX_PENDING stamps are kept
        (a run without a controller never gets a decision for them).
        """
        for stamp in sorted(self._rows)[:-MAX_PENDING]:
            del self._rows[stamp]
        now = time.monotonic()
        for stamp, (_msg, since) in sorted(self._strings.items()):
            if now - since > self._values['pose_timeout']:
                self.get_logger().warn(
                    f'poses of stamp {stamp} ns incomplete after '
                    f'{self._values["pose_timeout"]} s: metrics over the robots present',
                    throttle_duration_sec=5.0)
                self._try_publish(stamp, force=True)

    def publish_metrics(self, stamp_ns: int, present: np.ndarray, fields: np.ndarray,
                        sigma: np.ndarray) -> None:
        """Compute, publish and record the metrics of one decided step.

        Args:
            stamp_ns: Stamp of the poses and of the decision [ns].
            present: Indices (M,) of the robots whose poses are in `fields`.
            fields: Pose rows (M, 6) [x, y, qx, qy, qz, qw].
            sigma: The switching string (N,) the controller applied.

        """
        msg = SwarmMetrics()
        msg.header.stamp = time_from_ns(stamp_ns)
        msg.header.frame_id = 'world'
        msg.num_robots = int(present.size)
        msg.strategy = self.strategy
        msg.delta_star = float(delta_star(max(2, present.size)))
        if present.size >= 2:
            poses = poses_from_fields(fields)
            m = compute_metrics(poses, self.params)
            msg.kappa, msg.delta, msg.delta_tilde = m.kappa, m.delta, m.delta_tilde
            msg.eta, msg.min_distance = m.eta, m.min_distance
            msg.collisions = int(m.collisions)
            law = decide(self.strategy, poses, self.params, target=self.target)
            applied = sigma[present]
            msg.v = float(law.v)
            # sum_i sigma_i g_i, as the core computes it; NaN for sa (no Lyapunov function).
            msg.v_dot = (float('nan') if self.strategy == 'sa'
                         else float(np.where(applied, law.g, 0.0).sum()))
        else:
            for name in ('kappa', 'delta', 'delta_tilde', 'eta', 'v', 'v_dot', 'min_distance'):
                setattr(msg, name, float('nan'))
        data = serialize_message(msg)
        self._metrics_pub.publish(data)
        if self.bag is not None:
            self.bag.write(topics.METRICS_TOPIC, stamp_ns, data)
        self.metrics_count += 1
        self.last_metrics = msg
        self.written_stamp_ns = stamp_ns
        stop = self._values['stop_after']
        period_ns = int(round(self.params.T * 1e9))
        if stop > 0 and stamp_ns >= int(round(stop / self.params.T)) * period_ns:
            self.done = True

    def close(self) -> None:
        """Close the bag (idempotent): writes the summary and metadata.yaml."""
        if self.bag is not None:
            self.bag.close()
            self.get_logger().info(
                f'bag closed: {self.bag_path} ({self.metrics_count} metrics messages)')
            self.bag = None


def main(args=None) -> int:
    """Entry point of ``ros2 run swarm_clf_controller metrics_node``."""
    return run_node(MetricsNode, package='swarm_clf_controller', name='metrics_node',
                    doc=__doc__, specs={**swarm_param_specs(), **NODE_SPECS}, args=args)


if __name__ == '__main__':
    sys.exit(main())

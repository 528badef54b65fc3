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

"""Synthetic run bags for the bag, analysis, figure, replay and CLI tests.

A synthetic run moves N robots a little towards their centroid at every step of T, and
records what the node graph would: /swarm/simulator_info, /clock, every pose, every mode
bit, the switching string and the metrics. The metrics are those of the core modules
(swarm_core.metrics and .strategies), computed from the poses as the bag carries
them, so a recompute from the recorded poses must agree with them.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
import sys
import time
from typing import Sequence

import numpy as np
from swarm_analysis.bag_reader import make_typestore
from swarm_analysis.bag_writer import BagWriter
from swarm_core.geometry import transmit_poses, yaw_to_quaternion
from swarm_core.params import SwarmParams
from swarm_ros import topics

T_NS = 33_000_000
_TYPESTORE = None


def shared_typestore():
    """Return a shared typestore (building one takes ~0.1 s)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = make_typestore()
    return _TYPESTORE


@dataclasses.dataclass(frozen=True, eq=False)
class SyntheticRun:
    """What `write_run` recorded."""

    path: Path
    run_info: dict
    stamps_ns: np.ndarray
    poses: np.ndarray  # (K, N, 3), as the bag carries them (theta wrapped)
    modes: np.ndarray  # (K, N) bool
    g: np.ndarray  # (K, N)
    stale: np.ndarray  # (K, N) bool
    compute_time: np.ndarray
    metrics: dict  # field -> (K,) array
    messages: list  # [(topic, t_ns, bytes)] in write order
    writer: BagWriter | None  # the open writer when close=False


def make_poses(n: int, steps: int, seed: int) -> np.ndarray:
    """Return (steps, n, 3) poses contracting towards their centroid."""
    rng = np.random.default_rng(seed)
    p0 = rng.uniform(-0.8, 0.8, size=(n, 2))
    th0 = rng.uniform(-np.pi, np.pi, size=n)
    out = np.empty((steps, n, 3))
    for k in range(steps):
        c = p0.mean(axis=0)
        scale = 0.97 ** k
        out[k, :, :2] = c + (p0 - c) * scale
        out[k, :, 2] = th0 + 0.2 * k
    return out


def core_metrics(poses: np.ndarray, modes: np.ndarray, strategy: str,
                 params: SwarmParams) -> dict:
    """Return the metrics message fields the metrics node would publish."""
    from swarm_core.metrics import compute_metrics
    from swarm_core.strategies import decide
    m = compute_metrics(poses, params)
    law = decide(strategy, poses, params)
    return {'kappa': float(m.kappa), 'delta': float(m.delta),
            'delta_tilde': float(m.delta_tilde), 'eta': float(m.eta),
            'delta_star': float(m.delta_star), 'min_distance': float(m.min_distance),
            'collisions': int(m.collisions), 'v': float(law.v),
            'v_dot': float(np.sum(np.where(modes, law.g, 0.0)))}


def write_run(path: Path, *, n: int = 3, steps: int = 12, seed: int = 0,
              strategy: str = 'clf_ca', use_core: bool = True, poses: np.ndarray | None = None,
              run_info: dict | None = None, chunk_bytes: int | None = None,
              close: bool = True, stale_robot: int | None = None,
              with_metrics: bool = True,
              tamper: tuple[int, str, float] | None = None,
              info_updates: Sequence[tuple[int, dict]] = ()) -> SyntheticRun:
    """Record a synthetic run into a new bag at `path` and return what was written.

    tamper=(step, field, factor) multiplies one recorded metric by factor (the returned
    metrics hold the true value). Each (step, fields) of `info_updates` publishes the
    /swarm/simulator_info again at that step, after its poses, with `fields` added to
    the description (as a plant that reports e.g. its contacts as they change).
    """
    ts = shared_typestore()
    T = ts.types
    params = SwarmParams()
    poses = make_poses(n, steps, seed) if poses is None else np.asarray(poses, float)
    steps = poses.shape[0]
    sent = transmit_poses(poses)
    if run_info is None:
        run_info = {'num_robots': n, 'robot_prefix': 'robot', 'strategy': strategy,
                    'params': params.to_dict(), 'target': None, 'recorder': 'test'}
    kwargs = {} if chunk_bytes is None else {'chunk_bytes': chunk_bytes}
    bag = BagWriter(path, run_info=run_info, typestore=ts, **kwargs)
    regs = [(topics.qualify(topics.SIMULATOR_INFO_TOPIC), 'std_msgs/msg/String'),
            (topics.CLOCK_TOPIC, topics.CLOCK_TYPE)]
    regs += [(topics.qualify(topics.pose_topic(i)), topics.POSE_TYPE) for i in range(n)]
    regs += [(topics.qualify(topics.mode_topic(i)), topics.MODE_TYPE) for i in range(n)]
    regs += [(topics.qualify(topics.SWITCHING_STRING_TOPIC), topics.SWITCHING_STRING_TYPE),
             (topics.qualify(topics.METRICS_TOPIC), topics.METRICS_TYPE)]
    for topic, msgtype in regs:
        bag.add_topic(topic, msgtype)
    messages = []

    def put(topic, t_ns, msg, msgtype):
        raw = ts.serialize_cdr(msg, msgtype)
        bag.write(topic, t_ns, raw)
        messages.append((topic, t_ns, raw))

    Time = T['builtin_interfaces/msg/Time']
    Header = T['std_msgs/msg/Header']
    rng = np.random.default_rng(seed + 100)
    info = {'num_robots': n, 'seed': seed, 'timing': 'lockstep',
            'parameters': params.to_dict()}
    put(topics.qualify(topics.SIMULATOR_INFO_TOPIC), 0,
        T['std_msgs/msg/String'](data=json.dumps(info)),
        'std_msgs/msg/String')
    updates: dict[int, list[dict]] = {}
    for step, fields in info_updates:
        updates.setdefault(int(step), []).append(fields)
    modes = np.zeros((steps, n), bool)
    g = np.zeros((steps, n))
    stale = np.zeros((steps, n), bool)
    compute_time = rng.uniform(1e-4, 1e-3, size=steps)
    metrics = {name: np.zeros(steps) for name in (
        'kappa', 'delta', 'delta_tilde', 'eta', 'delta_star', 'v', 'v_dot', 'min_distance')}
    metrics['collisions'] = np.zeros(steps, np.int64)
    stamps = np.arange(steps, dtype=np.int64) * T_NS
    qx, qy, qz, qw = yaw_to_quaternion(poses[..., 2])
    for k in range(steps):
        t = int(stamps[k])
        stamp = Time(sec=t // 10**9, nanosec=t % 10**9)
        put(topics.CLOCK_TOPIC, t, T[topics.CLOCK_TYPE](clock=stamp), topics.CLOCK_TYPE)
        for i in range(n):
            msg = T[topics.POSE_TYPE](
                header=Header(stamp=stamp, frame_id='world'),
                pose=T['geometry_msgs/msg/Pose'](
                    position=T['geometry_msgs/msg/Point'](x=poses[k, i, 0],
                                                          y=poses[k, i, 1], z=0.0),
                    orientation=T['geometry_msgs/msg/Quaternion'](
                        x=qx[k, i], y=qy[k, i], z=qz[k, i], w=qw[k, i])))
            put(topics.qualify(topics.pose_topic(i)), t, msg, topics.POSE_TYPE)
        for fields in updates.get(k, ()):
            info = {**info, **fields}
            put(topics.qualify(topics.SIMULATOR_INFO_TOPIC), t,
                T['std_msgs/msg/String'](data=json.dumps(info)), 'std_msgs/msg/String')
        if use_core:
            from swarm_core.strategies import decide
            law = decide(strategy, sent[k], params)
            modes[k] = law.sigma
            g[k] = law.g
        else:
            modes[k] = rng.random(n) < 0.5
            g[k] = rng.normal(size=n)
        if stale_robot is not None and k % 3 == 1:
            stale[k, stale_robot] = True
            modes[k, stale_robot] = False
            g[k, stale_robot] = np.nan
        if use_core:
            values = core_metrics(sent[k], modes[k], strategy, params)
        else:
            values = {'kappa': rng.uniform(), 'delta': rng.uniform(1, 50),
                      'delta_tilde': rng.uniform(1, 20), 'eta': rng.uniform(0, 100),
                      'delta_star': 4.83, 'v': rng.uniform(), 'v_dot': -rng.uniform(),
                      'min_distance': rng.uniform(0.1, 1), 'collisions': 0}
        msg = T[topics.SWITCHING_STRING_TYPE](
            header=Header(stamp=stamp, frame_id=''), strategy=strategy,
            modes=modes[k].copy(), g=g[k].copy(), v=values['v'], v_dot=values['v_dot'],
            stale=np.nonzero(stale[k])[0].astype(np.uint32),
            demoted=np.zeros(0, dtype=np.uint32), compute_time=compute_time[k])
        put(topics.qualify(topics.SWITCHING_STRING_TOPIC), t, msg, topics.SWITCHING_STRING_TYPE)
        for i in range(n):
            put(topics.qualify(topics.mode_topic(i)), t,
                T[topics.MODE_TYPE](data=bool(modes[k, i])),
                topics.MODE_TYPE)
        for name, value in values.items():
            metrics[name][k] = value
        if tamper is not None and tamper[0] == k:
            values = dict(values)
            values[tamper[1]] = type(values[tamper[1]])(values[tamper[1]] * tamper[2])
        msg = T[topics.METRICS_TYPE](
            header=Header(stamp=stamp, frame_id='world'), num_robots=n, strategy=strategy,
            **values)
        if with_metrics:
            put(topics.qualify(topics.METRICS_TOPIC), t, msg, topics.METRICS_TYPE)
    if close:
        bag.close()
    return SyntheticRun(Path(path), run_info, stamps, sent, modes, g, stale, compute_time,
                        metrics, messages, None if close else bag)


def killed_writer_main() -> None:
    """Subprocess body: write a run with small chunks, report, then wait to be killed.

    argv: bag path, steps, and optionally chunk_bytes (default 2048). Prints "flushed
    <count> written <count>" once done writing (flushed: messages in chunks already on
    disk).
    """
    path, steps = Path(sys.argv[1]), int(sys.argv[2])
    chunk_bytes = int(sys.argv[3]) if len(sys.argv) > 3 else 2048
    run = write_run(path, n=3, steps=steps, use_core=False, chunk_bytes=chunk_bytes,
                    close=False)
    writer = run.writer
    if writer is None:  # pragma: no cover - close=False keeps the writer
        raise RuntimeError('write_run closed the writer')
    print(f'flushed {writer.messages_flushed} written {writer.messages_written}', flush=True)
    time.sleep(60)


if __name__ == '__main__':
    killed_writer_main()

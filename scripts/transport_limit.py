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

"""The transport's limit: the most lockstep steps per second rclpy gives on this machine.

Two (or three) bare rclpy processes, each a worker of this module started with
``sys.executable``, exchange per step what the batched graph exchanges and do no work:

- the plant publishes one geometry_msgs/PoseArray of N poses on ``swarm/poses``;
- the controller answers each frame with one swarm_interfaces/ModeFrame of N bits on
  ``swarm/modes``, stamped as the frame it answers;
- the plant sends step k + 1 only once the reply of step k is in (lockstep);
- with three processes, a recorder-like third process subscribes to both topics; the
  plant waits for nothing from it, and it reports whether it received every frame.

Frames are serialized once and published as bytes, and received as bytes
(``raw=True``), as the graph's batched transport does (only the stamp is rewritten per
step); QoS is the graph's (``swarm_ros.qos.DATA_QOS``), the executor the graph's
(``swarm_ros.executors.make_executor``). After a warm-up, the plant times --repeats
windows of --seconds each; the figure is the median of their steps per second (and the
round trip of a step, p50 and p99). Discovery is kept on this machine
(ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST), on a ROS domain that no other process uses,
held through ``swarm_ros.domains`` unless ROS_DOMAIN_ID is set.

Importable: ``measure(n, processes)`` and ``measure_all(sizes)`` return the figures as
dicts; the bench scripts call them to measure the limit in their own run.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import struct
import subprocess
import sys
import time
from typing import Any, Sequence

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

import numpy as np  # noqa: E402
from swarm_ros.batched import encode_mode_frame, encode_pose_array  # noqa: E402
from swarm_ros.domains import hold_process_domain  # noqa: E402

__all__ = ['find', 'fmt_ratio', 'json_line', 'main', 'measure', 'measure_all', 'ratios',
           'summary_lines']

#: Topics of the exchange (the batched graph's names; on a domain of its own).
POSES_TOPIC = 'swarm/poses'
MODES_TOPIC = 'swarm/modes'

#: Step k is stamped k * STEP_NS (the graph's period, as its plant stamps frames).
STEP_NS = 33_000_000

#: The stamp (sec, nanosec) of the last frame: the workers stop once it is answered.
END_STAMP = (2**31 - 1, 0)

ROLES = ('plant', 'controller', 'recorder')


def _stamp(data: bytes | memoryview) -> tuple[int, int]:
    """Return (sec, nanosec) of a serialized little-endian message's header stamp."""
    sec, nanosec = struct.unpack_from('<iI', data, 4)
    return sec, nanosec


def _stamp_of_step(k: int) -> tuple[int, int]:
    sec, nanosec = divmod(k * STEP_NS, 1_000_000_000)
    return sec, nanosec


class _Worker:
    """One rclpy node in a Context of its own, spun on the graph's executor."""

    def __init__(self, name: str) -> None:
        """Start rclpy and create the node and its executor."""
        import rclpy
        from rclpy.context import Context
        from rclpy.task import Future
        from swarm_ros.executors import make_executor

        self.rclpy = rclpy
        self.context = Context()
        rclpy.init(context=self.context, args=['--ros-args', '--log-level', 'warn'])
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = make_executor(self.context)
        self.executor.add_node(self.node)
        self.done = Future()

    def spin_until_done(self, timeout: float) -> bool:
        """Spin until `done` or `timeout` wall seconds; return whether it is done."""
        self.executor.spin_until_future_complete(self.done, timeout_sec=timeout)
        return self.done.done()

    def close(self) -> None:
        """Destroy the node and shut its Context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)


def _types():
    from geometry_msgs.msg import PoseArray
    from swarm_interfaces.msg import ModeFrame
    from swarm_ros.qos import DATA_QOS
    return PoseArray, ModeFrame, DATA_QOS


def _pose_frame(n: int) -> bytearray:
    rng = np.random.default_rng(1)
    poses = np.column_stack([rng.uniform(-1.5, 1.5, n), rng.uniform(-1.0, 1.0, n),
                             rng.uniform(-math.pi, math.pi, n)])
    return bytearray(encode_pose_array(poses, 0))


def run_plant(n: int, readers: int, seconds: float, repeats: int, warmup: int,
              timeout: float) -> dict[str, Any]:
    """Publish frames in lockstep with the controller's replies; return the timings.

    Args:
        n: Poses per frame.
        readers: Subscribers of the poses to wait for (controller, recorder).
        seconds: Wall seconds of each timed window.
        repeats: Timed windows.
        warmup: Steps before the first window.
        timeout: Give up after this many wall seconds (RuntimeError).

    Returns:
        Steps per second and step count of each window, the round trips of the steps of
        the windows (p50, p99, s), frame sizes and the steps taken.

    Raises:
        RuntimeError: No peer, or the run did not end within `timeout`.

    """
    pose_array, mode_frame, qos = _types()
    worker = _Worker('limit_plant')
    node = worker.node
    try:
        pub = node.create_publisher(pose_array, POSES_TOPIC, qos)
        frame = _pose_frame(n)
        state: dict[str, Any] = {'k': 0, 'stale': 0, 'windows': [], 'round_trips': [],
                                 'started': False}

        def send(stamp: tuple[int, int]) -> None:
            struct.pack_into('<iI', frame, 4, *stamp)
            state['expect'] = stamp
            state['sent'] = time.perf_counter()
            pub.publish(bytes(frame))

        def on_reply(data: bytes) -> None:
            now = time.perf_counter()
            if _stamp(data) != state['expect']:
                state['stale'] += 1  # A repeat of the first frame's answer (start-up).
                return
            if state['expect'] == END_STAMP:
                worker.done.set_result(True)
                return
            state['started'] = True
            k = state['k'] = state['k'] + 1
            if k == warmup:
                state['window'] = (k, now)
            elif k > warmup:
                state['round_trips'].append(now - state['sent'])
                k0, t0 = state['window']
                if now - t0 >= seconds:
                    state['windows'].append(((k - k0) / (now - t0), k - k0))
                    state['window'] = (k, now)
                    if len(state['windows']) == repeats:
                        send(END_STAMP)
                        return
            send(_stamp_of_step(k))

        node.create_subscription(mode_frame, MODES_TOPIC, on_reply, qos, raw=True)
        deadline = time.monotonic() + timeout
        while (pub.get_subscription_count() < readers
               or node.count_publishers(MODES_TOPIC) < 1
               or node.count_subscribers(MODES_TOPIC) < readers):
            if time.monotonic() > deadline:
                raise RuntimeError(f'plant: {pub.get_subscription_count()} of {readers} '
                                   'readers discovered')
            worker.executor.spin_once(timeout_sec=0.05)

        def knock() -> None:
            # The first frame again until its answer arrives: a reply published before
            # the controller's writer matched this reader is not delivered.
            if state['started']:
                timer.cancel()
            else:
                send(_stamp_of_step(0))

        timer = node.create_timer(0.2, knock)
        send(_stamp_of_step(0))
        if not worker.spin_until_done(max(1.0, deadline - time.monotonic())):
            raise RuntimeError(f'plant: not done within {timeout:g} s '
                               f'(step {state["k"]}, {len(state["windows"])} windows)')
        node.destroy_timer(timer)
        pub.wait_for_all_acked(_duration(5.0))
        trips = np.asarray(state['round_trips'])
        return {'rates': [w[0] for w in state['windows']],
                'window_steps': [w[1] for w in state['windows']],
                'round_trip_p50': float(np.percentile(trips, 50)),
                'round_trip_p99': float(np.percentile(trips, 99)),
                'steps': state['k'], 'stale_replies': state['stale'],
                'pose_frame_bytes': len(frame)}
    finally:
        worker.close()


def _duration(seconds: float):
    from rclpy.duration import Duration
    return Duration(nanoseconds=int(seconds * 1e9))


def run_controller(n: int, timeout: float) -> dict[str, Any]:
    """Answer every pose frame at once with a ModeFrame of the same stamp; no work."""
    pose_array, mode_frame, qos = _types()
    worker = _Worker('limit_controller')
    try:
        reply = encode_mode_frame(np.zeros(n, dtype=bool), 0)
        head, tail = reply[:4], reply[12:]
        pub = worker.node.create_publisher(mode_frame, MODES_TOPIC, qos)
        answered = [0]

        def on_poses(data: bytes) -> None:
            stamp = bytes(data[4:12])
            pub.publish(head + stamp + tail)
            answered[0] += 1
            if struct.unpack('<iI', stamp) == END_STAMP:
                worker.done.set_result(True)

        worker.node.create_subscription(pose_array, POSES_TOPIC, on_poses, qos, raw=True)
        done = worker.spin_until_done(timeout)
        if done:
            pub.wait_for_all_acked(_duration(5.0))
        return {'answered': answered[0], 'done': done, 'mode_frame_bytes': len(reply)}
    finally:
        worker.close()


def run_recorder(timeout: float) -> dict[str, Any]:
    """Receive both topics until both end frames; count the distinct stamps of each."""
    pose_array, mode_frame, qos = _types()
    worker = _Worker('limit_recorder')
    try:
        seen: dict[str, set[tuple[int, int]]] = {'poses': set(), 'modes': set()}
        sizes: dict[str, set[int]] = {'poses': set(), 'modes': set()}

        def on(kind: str, data: bytes) -> None:
            seen[kind].add(_stamp(data))
            sizes[kind].add(len(data))
            if all(END_STAMP in s for s in seen.values()):
                worker.done.set_result(True)

        worker.node.create_subscription(pose_array, POSES_TOPIC,
                                        lambda d: on('poses', d), qos, raw=True)
        worker.node.create_subscription(mode_frame, MODES_TOPIC,
                                        lambda d: on('modes', d), qos, raw=True)
        done = worker.spin_until_done(timeout)
        return {'done': done, **{k: len(s - {END_STAMP}) for k, s in seen.items()},
                'sizes': {k: sorted(v) for k, v in sizes.items()}}
    finally:
        worker.close()


def _worker_command(role: str, args: Sequence[str]) -> list[str]:
    return [sys.executable, os.path.abspath(__file__), '--worker', role, *args]


def measure(n: int, processes: int = 2, *, seconds: float = 2.0, repeats: int = 3,
            warmup: int = 200, timeout: float = 120.0) -> dict[str, Any]:
    """Measure the lockstep limit at `n` poses with 2 or 3 processes.

    Args:
        n: Poses per frame (the swarm size N).
        processes: 2 (plant, controller) or 3 (and a recorder on both topics).
        seconds: Wall seconds of each timed window.
        repeats: Timed windows; the median of their steps per second is reported.
        warmup: Untimed steps first.
        timeout: Wall seconds after which the workers are stopped (RuntimeError).

    Returns:
        A dict: n, processes, steps_per_s (median), rates (each window), x_real_time
        (steps_per_s times the period of 33 ms), round_trip_p50_ms, round_trip_p99_ms,
        frame sizes, and for three processes recorder_kept_every_frame.

    Raises:
        RuntimeError: A worker failed or did not end within `timeout`.
        ValueError: `processes` is neither 2 nor 3.

    """
    if processes not in (2, 3):
        raise ValueError(f'processes must be 2 or 3, got {processes}')
    common = ['--sizes', str(n), '--timeout', f'{timeout:g}']
    roles = ['controller', 'recorder'][:processes - 1]
    procs = {role: subprocess.Popen(_worker_command(role, common), stdout=subprocess.PIPE,
                                    text=True) for role in roles}
    procs['plant'] = subprocess.Popen(
        _worker_command('plant', [*common, '--processes', str(processes), '--seconds',
                                  f'{seconds:g}', '--repeats', str(repeats), '--warmup',
                                  str(warmup)]), stdout=subprocess.PIPE, text=True)
    out: dict[str, dict[str, Any]] = {}
    try:
        for role in ('plant', *roles):
            try:
                text, _ = procs[role].communicate(timeout=timeout + 30.0)
            except subprocess.TimeoutExpired:
                raise RuntimeError(f'transport_limit: the {role} did not end') from None
            if procs[role].returncode != 0:
                raise RuntimeError(f'transport_limit: the {role} failed '
                                   f'(exit {procs[role].returncode})')
            out[role] = json.loads(text.strip().splitlines()[-1])
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    plant = out['plant']
    sps = statistics.median(plant['rates'])
    result: dict[str, Any] = {
        'n': n, 'processes': processes, 'steps_per_s': sps, 'rates': plant['rates'],
        'x_real_time': sps * STEP_NS * 1e-9,
        'round_trip_p50_ms': 1e3 * plant['round_trip_p50'],
        'round_trip_p99_ms': 1e3 * plant['round_trip_p99'],
        'steps': plant['steps'], 'pose_frame_bytes': plant['pose_frame_bytes'],
        'mode_frame_bytes': out['controller']['mode_frame_bytes']}
    if processes == 3:
        rec = out['recorder']
        sent = {'poses': plant['pose_frame_bytes'],
                'modes': out['controller']['mode_frame_bytes']}
        # Every frame whole: one size per topic, the one sent (the middleware pads a
        # serialized message to a multiple of 4 bytes).
        whole = all(len(rec['sizes'][k]) == 1 and 0 <= rec['sizes'][k][0] - size < 4
                    for k, size in sent.items())
        result['recorder_kept_every_frame'] = bool(
            rec['done'] and rec['poses'] == rec['modes'] == plant['steps'] and whole)
    return result


def measure_all(sizes: Sequence[int], process_counts: Sequence[int] = (2, 3),
                **kwargs: Any) -> list[dict[str, Any]]:
    """Return `measure` of every size and process count (sizes outer)."""
    return [measure(n, p, **kwargs) for n in sizes for p in process_counts]


def find(limits: Sequence[dict[str, Any]], n: int, processes: int) -> dict[str, Any] | None:
    """Return the figures of `n` and `processes` among `limits`, or None."""
    for lim in limits:
        if lim['n'] == n and lim['processes'] == processes:
            return lim
    return None


def ratios(steps_per_s: float, limits: Sequence[dict[str, Any]],
           n: int) -> dict[str, float | None]:
    """Return steps_per_s over the limit at `n` of each process count ('2', '3').

    None where the limit at `n` with that many processes was not measured.
    """
    out: dict[str, float | None] = {}
    for processes in (2, 3):
        lim = find(limits, n, processes)
        out[str(processes)] = None if lim is None else steps_per_s / lim['steps_per_s']
    return out


def fmt_ratio(value: float | None) -> str:
    """Format a ratio from `ratios` ('-' for None)."""
    return '-' if value is None else f'{value:.2f}'


def json_line(obj: Any) -> str:
    """Return `obj` as one line of strict JSON: NaN and infinities become null."""
    def clean(value: Any) -> Any:
        if isinstance(value, dict):
            return {str(k): clean(v) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [clean(v) for v in value]
        if isinstance(value, (float, np.floating)):
            return float(value) if math.isfinite(value) else None
        if isinstance(value, np.integer):
            return int(value)
        return value

    return json.dumps(clean(obj), allow_nan=False)


def summary_lines(limits: Sequence[dict[str, Any]]) -> list[str]:
    """Return a Markdown table of the limits' figures."""
    lines = ['| N | processes | steps/s (median) | x real time | round trip p50 [ms] '
             '| p99 [ms] | recorder kept every frame |',
             '|---|---|---|---|---|---|---|']
    for lim in limits:
        kept = lim.get('recorder_kept_every_frame')
        lines.append(f'| {lim["n"]} | {lim["processes"]} | {lim["steps_per_s"]:.0f} | '
                     f'{lim["x_real_time"]:.1f} | {lim["round_trip_p50_ms"]:.3f} | '
                     f'{lim["round_trip_p99_ms"]:.3f} | '
                     f'{"-" if kept is None else ("yes" if kept else "NO")} |')
    return lines


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Parse the command line (the workers' options are hidden)."""
    parser = argparse.ArgumentParser(
        description='Measure the transport limit: two (and three) bare rclpy processes '
                    'exchanging, in lockstep, one PoseArray of N poses and one ModeFrame '
                    'reply per step with no work done (DATA_QOS, the EventsExecutor). '
                    'Prints the median steps per second over repeats after a warm-up.')
    parser.add_argument('--sizes', default='6,1000',
                        help='comma-separated swarm sizes N (6,1000)')
    parser.add_argument('--processes', default='2,3',
                        help='comma-separated process counts, 2 and/or 3 (2,3)')
    parser.add_argument('--seconds', type=float, default=2.0,
                        help='wall seconds of each timed window (2)')
    parser.add_argument('--repeats', type=int, default=3,
                        help='timed windows; the median is reported (3)')
    parser.add_argument('--warmup', type=int, default=200,
                        help='untimed steps before the first window (200)')
    parser.add_argument('--timeout', type=float, default=120.0,
                        help='wall seconds before a measurement is given up (120)')
    parser.add_argument('--json', action='store_true',
                        help='print the figures as one JSON object on the last line')
    parser.add_argument('--worker', choices=ROLES, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    try:
        args.sizes = [int(s) for s in args.sizes.split(',') if s.strip()]
        args.processes = [int(s) for s in args.processes.split(',') if s.strip()]
    except ValueError:
        parser.error('--sizes and --processes take integers separated by commas')
    if not args.sizes or min(args.sizes) < 1:
        parser.error(f'--sizes needs N >= 1, got {args.sizes}')
    if not args.processes or not set(args.processes) <= {2, 3}:
        parser.error(f'--processes takes 2 and/or 3, got {args.processes}')
    if args.repeats < 1 or args.warmup < 1:
        parser.error('--repeats and --warmup must be >= 1')
    if not (math.isfinite(args.seconds) and args.seconds > 0.0):
        parser.error(f'--seconds must be a positive number, got {args.seconds}')
    return args


def _worker_main(args: argparse.Namespace) -> int:
    n = args.sizes[0]
    if args.worker == 'plant':
        out = run_plant(n, args.processes[0] - 1, args.seconds, args.repeats, args.warmup,
                        args.timeout)
    elif args.worker == 'controller':
        out = run_controller(n, args.timeout)
    else:
        out = run_recorder(args.timeout)
    print(json.dumps(out), flush=True)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Measure and print the limits; return the exit code."""
    args = parse_args(argv)
    if args.worker:
        return _worker_main(args)
    hold_process_domain()
    load = ', '.join(f'{x:.2f}' for x in os.getloadavg())
    print(f'# transport_limit  python {sys.version.split()[0]}  cpus {os.cpu_count()}  '
          f'load {load}  ROS_DOMAIN_ID={os.environ["ROS_DOMAIN_ID"]}', flush=True)
    limits = measure_all(args.sizes, args.processes, seconds=args.seconds,
                         repeats=args.repeats, warmup=args.warmup, timeout=args.timeout)
    for line in summary_lines(limits):
        print(line)
    load_end = ', '.join(f'{x:.2f}' for x in os.getloadavg())
    print(f'(load after: {load_end})')
    if args.json:
        print(json_line({'script': 'transport_limit', 'load_start': load,
                         'load_end': load_end, 'limit': limits}))
    return 0


if __name__ == '__main__':
    sys.exit(main())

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

"""Benchmark of the graph's two transports: per-robot topics against batched frames.

BASELINE: transport ``per_robot`` (a topic per robot and direction, the implementation
before the batched frames), measured in the same run on the same inputs as ``batched``.

1. Lockstep in one process (``swarm_bringup.lockstep.run_graph``, with the recorder):
   steps per wall second after start-up, and simulated seconds per wall second, at
   N = 6, 50 and 1000 (--lockstep-sizes); medians over --repeats.
2. Realtime across processes, as users run it: simulator, controller and metrics nodes
   started with their installed executables (``node_command``), and a probe node in this
   process on /swarm/switching_string and on the pose topics. For each step the probe
   takes the latency from the poses' stamp (the simulator's ROS time) to the decision's
   arrival; a period misses its deadline when its decision arrives more than T after
   its poses, or never. Reported per 1000 periods, with latency p50 and p99, at N = 100,
   300 and 1000 (--realtime-sizes). The recorder keeps up when its bag holds every pose
   frame (batched) or pose message (per robot) the probe received in a window of the
   run; the bag size per minute of the recorder's wall time is reported too.

3. The transport's limit, in the same run (``transport_limit.measure_all``): two and
   three bare rclpy processes exchanging, in lockstep, one PoseArray of N poses and one
   ModeFrame per step with no work done, at --limit-sizes (the lockstep sizes); each
   lockstep figure (steps per second after start-up) is also given as a ratio to it.

The benchmark runs on a ROS domain no other process uses, held through
``swarm_ros.domains`` unless ROS_DOMAIN_ID is set. With --json the last line of stdout
is one JSON object of every figure above. A quick run:
``python scripts/bench_transport.py --sizes 6 --duration 5 --repeats 1``.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from swarm_analysis.bag_reader import iter_raw_messages  # noqa: E402
from swarm_analysis.run_data import read_run  # noqa: E402
from swarm_bringup import lockstep  # noqa: E402
from swarm_bringup.graph import GraphConfig, node_command, node_parameters  # noqa: E402
from swarm_core.initial import arena_for  # noqa: E402
from swarm_interfaces.msg import SwitchingString  # noqa: E402
from swarm_ros import topics  # noqa: E402
from swarm_ros.batched import decode_pose_array  # noqa: E402
from swarm_ros.cdr import decode_pose  # noqa: E402
from swarm_ros.domains import hold_process_domain  # noqa: E402
from swarm_ros.messages import ns_from_time  # noqa: E402
from swarm_ros.qos import DATA_QOS  # noqa: E402
import transport_limit  # noqa: E402

TRANSPORTS = ('per_robot', 'batched')
T = 0.033


def _sizes(parser: argparse.ArgumentParser, option: str, text: str) -> list[int]:
    """Return the comma-separated sizes of `option`, or exit with a usage error."""
    try:
        sizes = [int(x) for x in text.split(',') if x.strip()]
    except ValueError:
        parser.error(f'{option} must be integers separated by commas, got {text!r}')
    if not sizes or min(sizes) < 2:
        parser.error(f'{option} needs swarm sizes N >= 2, got {text!r}')
    return sizes


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Parse the command line."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--lockstep-sizes', default='6,50,1000')
    parser.add_argument('--realtime-sizes', default='100,300,1000')
    parser.add_argument('--sizes', default=None,
                        help='sets both --lockstep-sizes and --realtime-sizes')
    parser.add_argument('--repeats', type=int, default=3,
                        help="lockstep repeats and the limit's timed windows (median)")
    parser.add_argument('--lockstep-duration', type=float, default=10.0,
                        help='simulated seconds per lockstep run (N >= 1000: a tenth)')
    parser.add_argument('--realtime-duration', type=float, default=20.0,
                        help='wall seconds of each realtime run after start-up')
    parser.add_argument('--duration', type=float, default=None,
                        help='sets both --lockstep-duration and --realtime-duration')
    parser.add_argument('--transports', default=','.join(TRANSPORTS),
                        help='comma-separated transports, the baseline per_robot first '
                             f'(default {",".join(TRANSPORTS)})')
    parser.add_argument('--skip-lockstep', action='store_true')
    parser.add_argument('--skip-realtime', action='store_true')
    parser.add_argument('--limit-sizes', default=None,
                        help="sizes N of the transport's limit (default: the lockstep sizes)")
    parser.add_argument('--limit-seconds', type=float, default=2.0,
                        help='wall seconds of each timed window of the limit (2)')
    parser.add_argument('--skip-limit', action='store_true',
                        help="do not measure the transport's limit")
    parser.add_argument('--json', action='store_true',
                        help='print every figure as one JSON object on the last line')
    args = parser.parse_args(argv)
    if args.sizes is not None:
        args.lockstep_sizes = args.realtime_sizes = args.sizes
    if args.duration is not None:
        args.lockstep_duration = args.realtime_duration = args.duration
    args.lockstep_sizes = _sizes(parser, '--lockstep-sizes', args.lockstep_sizes)
    args.realtime_sizes = _sizes(parser, '--realtime-sizes', args.realtime_sizes)
    args.limit_sizes = (list(args.lockstep_sizes) if args.limit_sizes is None
                        else _sizes(parser, '--limit-sizes', args.limit_sizes))
    args.transports = tuple(t.strip() for t in args.transports.split(',') if t.strip())
    if not args.transports or not set(args.transports) <= set(TRANSPORTS):
        parser.error(f'--transports takes {", ".join(TRANSPORTS)}, got {args.transports}')
    if args.repeats < 1:
        parser.error(f'--repeats must be >= 1, got {args.repeats}')
    for name in ('lockstep_duration', 'realtime_duration', 'limit_seconds'):
        value = getattr(args, name)
        if not (value > 0.0 and value < float('inf')):
            parser.error(f'--{name.replace("_", "-")} must be positive, got {value}')
    return args


def load() -> str:
    """Return the load averages (1, 5, 15 min) as text."""
    return ', '.join(f'{x:.2f}' for x in os.getloadavg())


def lockstep_run(n: int, transport: str, duration: float, bag_dir: str) -> dict:
    """Run the graph once in lockstep with the recorder; return steps/s and x real time."""
    marks: list[tuple[int, float]] = []

    def progress(step: int, _total: int) -> None:
        if step >= 1:
            marks.append((step, time.perf_counter()))

    tic = time.perf_counter()
    result = lockstep.run_graph(
        GraphConfig(num_robots=n, duration=duration, transport=transport, bag_dir=bag_dir,
                    run_name=f'{transport}_{n}', seed=1, arena=arena_for(n)),
        progress=progress, log_level='warn')
    wall = time.perf_counter() - tic
    (k0, t0), (k1, t1) = marks[0], marks[-1]
    shutil.rmtree(result.bag_path, ignore_errors=True)
    return {'steps_per_s': (k1 - k0) / (t1 - t0), 'x_real_time': result.steps * T / wall}


class Probe:
    """Receives decisions and pose messages; keeps their arrival times (ROS time)."""

    def __init__(self, n: int, transport: str) -> None:
        """Subscribe to the decisions and to the poses of `transport` in a new Context."""
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('transport_probe', context=self.context)
        self.latency: dict[int, float] = {}
        self.window: tuple[int, int] | None = None
        self.seen: set[tuple[str, int]] = set()
        self.node.create_subscription(SwitchingString, topics.SWITCHING_STRING_TOPIC,
                                      self._string, DATA_QOS)
        if transport == 'batched':
            name = topics.qualify(topics.POSES_TOPIC)
            self.node.create_subscription(
                rclpy_type(topics.POSES_TYPE), topics.POSES_TOPIC,
                lambda data: self._pose(name, decode_pose_array(data)[0]), DATA_QOS, raw=True)
        else:
            for i in range(n):
                name = topics.qualify(topics.pose_topic(i))
                self.node.create_subscription(
                    rclpy_type(topics.POSE_TYPE), topics.pose_topic(i),
                    lambda data, name=name: self._pose(name, decode_pose(data)[0]), DATA_QOS,
                    raw=True)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def _string(self, msg: SwitchingString) -> None:
        """Keep the latency of the first decision of each stamp."""
        stamp = ns_from_time(msg.header.stamp)
        self.latency.setdefault(stamp, (self.node.get_clock().now().nanoseconds - stamp) * 1e-9)

    def _pose(self, topic: str, stamp: int) -> None:
        """Keep (topic, stamp) of a pose message stamped inside the window."""
        if self.window is not None and self.window[0] <= stamp <= self.window[1]:
            self.seen.add((topic, stamp))

    def spin_for(self, seconds: float) -> None:
        """Spin the probe for `seconds` of wall time."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def close(self) -> None:
        """Destroy the node and shut its Context down."""
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def rclpy_type(name: str):
    """Return the rclpy message class of a type name 'package/msg/Type'."""
    package, _, cls = name.split('/')
    module = __import__(f'{package}.msg', fromlist=[cls])
    return getattr(module, cls)


def realtime_run(n: int, transport: str, seconds: float, bag_dir: Path) -> dict:
    """Run the three node processes in realtime for `seconds`; return the probe's figures."""
    config = GraphConfig(num_robots=n, duration=0.0, timing_mode='realtime',
                         transport=transport, bag_dir=str(bag_dir), run_name=f'rt_{n}',
                         arena=arena_for(n))
    values = node_parameters(config)
    probe = Probe(n, transport)
    started = time.monotonic()
    procs = [subprocess.Popen(node_command(node, values[node]), stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)
             for node in ('metrics_node', 'controller_node', 'simulator_node')]
    try:
        # Start-up: until decisions flow (discovery of N topics per direction takes time).
        end = time.monotonic() + 120.0
        while len(probe.latency) < 10 and time.monotonic() < end:
            probe.spin_for(0.2)
        if len(probe.latency) < 10:
            raise RuntimeError(f'realtime N={n} {transport}: no decisions within 120 s')
        start_stamp = max(probe.latency)
        # Pose messages stamped in the next `seconds` of the poses' time: kept to compare.
        probe.window = (start_stamp + 1, start_stamp + int(seconds * 1e9))
        probe.spin_for(seconds + 1.0)
    finally:
        recorded_for = time.monotonic() - started
        for proc in procs:
            proc.send_signal(signal.SIGINT)
        for proc in procs:
            try:
                proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                proc.kill()
        probe.close()
    stamps = sorted(s for s in probe.latency if s > start_stamp)
    periods = max(1, int(round((stamps[-1] - stamps[0]) * 1e-9 / T)) + 1)
    lat = np.array([probe.latency[s] for s in stamps])
    late = int((lat > T).sum())
    missing = max(0, periods - len(stamps))
    run = read_run(bag_dir / f'rt_{n}')
    messages, _ = iter_raw_messages(bag_dir / f'rt_{n}')
    in_bag = set()
    for m in messages:
        if m.topic.endswith('/pose') or m.topic == topics.qualify(topics.POSES_TOPIC):
            decode = decode_pose if m.topic.endswith('/pose') else decode_pose_array
            in_bag.add((m.topic, decode(m.data)[0]))
    recorded = len(probe.seen & in_bag)
    size = sum(p.stat().st_size for p in (bag_dir / f'rt_{n}').glob('*'))
    return {'missed_per_1000': 1000.0 * (late + missing) / periods,
            'p50_ms': 1e3 * float(np.percentile(lat, 50)),
            'p99_ms': 1e3 * float(np.percentile(lat, 99)),
            'periods': periods, 'poses_seen': len(probe.seen), 'recorded': recorded,
            'bag_mb_per_min': size / 1e6 / recorded_for * 60.0,
            'compute_ms': 1e3 * float(np.median(run.switching.compute_time))}


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its tables; return the exit code."""
    args = parse_args(argv)
    hold_process_domain()
    load_start = load()
    print(f'# bench_transport  python {sys.version.split()[0]}  cpus {os.cpu_count()}  '
          f'load {load_start}  ROS_DOMAIN_ID={os.environ.get("ROS_DOMAIN_ID")}', flush=True)
    lockstep_rows: list[dict] = []
    realtime_rows: list[dict] = []
    limits: list[dict] = []
    tmp = Path(tempfile.mkdtemp(prefix='bench_transport_'))
    try:
        if not args.skip_lockstep:
            print('\n## Lockstep, one process, with the recorder (medians)')
            print('| N | transport | steps/s | x real time | ratio to per_robot |')
            print('|---|---|---|---|---|')
            for n in args.lockstep_sizes:
                duration = args.lockstep_duration / (10.0 if n >= 1000 else 1.0)
                repeats = 1 if n >= 1000 else args.repeats
                got: dict[str, list[dict]] = {t: [] for t in args.transports}
                for k in range(repeats):
                    for t in (args.transports if k % 2 == 0 else args.transports[::-1]):
                        got[t].append(lockstep_run(n, t, duration, str(tmp)))
                base = (statistics.median(r['steps_per_s'] for r in got['per_robot'])
                        if 'per_robot' in got else None)
                for t in args.transports:
                    sps = statistics.median(r['steps_per_s'] for r in got[t])
                    xrt = statistics.median(r['x_real_time'] for r in got[t])
                    lockstep_rows.append({
                        'n': n, 'transport': t, 'steps_per_s': sps, 'x_real_time': xrt,
                        'repeats': repeats, 'duration_s': duration,
                        'ratio_to_per_robot': None if base is None else sps / base})
                    print(f'| {n} | {t} | {sps:.1f} | {xrt:.1f} | '
                          f'{transport_limit.fmt_ratio(lockstep_rows[-1]["ratio_to_per_robot"])}'
                          ' |', flush=True)
            print(f'(load after: {load()})')
        if not args.skip_realtime:
            print(f'\n## Realtime, three processes, {args.realtime_duration:g} s each')
            print('| N | transport | missed deadlines /1000 | latency p50 [ms] | p99 [ms] '
                  '| decision [ms] | poses seen / recorded | bag [MB/min] |')
            print('|---|---|---|---|---|---|---|---|')
            for n in args.realtime_sizes:
                for t in args.transports:
                    folder = tmp / f'{t}_{n}'
                    try:
                        r = realtime_run(n, t, args.realtime_duration, folder)
                    except RuntimeError as exc:
                        print(f'| {n} | {t} | {exc} | | | | | |', flush=True)
                        realtime_rows.append({'n': n, 'transport': t, 'error': str(exc)})
                        continue
                    realtime_rows.append({'n': n, 'transport': t, **r})
                    print(f'| {n} | {t} | {r["missed_per_1000"]:.1f} | {r["p50_ms"]:.1f} | '
                          f'{r["p99_ms"]:.1f} | {r["compute_ms"]:.2f} | '
                          f'{r["poses_seen"]} / {r["recorded"]} | '
                          f'{r["bag_mb_per_min"]:.1f} |', flush=True)
                    shutil.rmtree(folder, ignore_errors=True)
            print(f'(load after: {load()})')
        if not args.skip_limit:
            limits = transport_limit.measure_all(args.limit_sizes, seconds=args.limit_seconds,
                                                 repeats=args.repeats)
            print("\n## The transport's limit, same run (bare rclpy processes, a PoseArray of "
                  'N poses and a ModeFrame reply per step, lockstep, no work; median of '
                  f'{args.repeats} windows of {args.limit_seconds:g} s)')
            for line in transport_limit.summary_lines(limits):
                print(line)
            for row in lockstep_rows:
                row['ratio_to_limit'] = transport_limit.ratios(row['steps_per_s'], limits,
                                                               row['n'])
            if lockstep_rows:
                print('\n## Lockstep steps/s over the limit at the same N (2 processes: '
                      'plant, controller; 3: and a recorder)')
                print('| N | transport | steps/s | / limit, 2 processes | '
                      '/ limit, 3 processes |')
                print('|---|---|---|---|---|')
                for row in lockstep_rows:
                    ratio = row['ratio_to_limit']
                    print(f'| {row["n"]} | {row["transport"]} | {row["steps_per_s"]:.1f} | '
                          f'{transport_limit.fmt_ratio(ratio["2"])} | '
                          f'{transport_limit.fmt_ratio(ratio["3"])} |')
            print(f'(load after: {load()})')
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if args.json:
        print(transport_limit.json_line({
            'script': 'bench_transport', 'cpus': os.cpu_count(), 'load_start': load_start,
            'load_end': load(), 'lockstep': lockstep_rows, 'realtime': realtime_rows,
            'limit': limits}))
    return 0


if __name__ == '__main__':
    sys.exit(main())

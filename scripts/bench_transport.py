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
2b. Where the realtime latency goes (--tail-sizes, batched): the same graph with the
   nodes under ``timed_node.py`` (their own code, some methods wrapped with timers), with
   the recorder on and off (and at --recorder-nice) in turn, --tail-repeats times. Per
   decision: the plant's stamp to its poses published, (a) to the controller's frame
   callback (DDS and executor wait), (b) decoding, (c) the join (the pose set, and the
   controller's per-robot fates), (d) the law, (e) the shield, (f) the message and
   publishing, each median and p99 and the mean over the decisions later than 10 ms; the
   callback's wall against its thread's CPU time (the difference is time without a
   core); the CPU each process used; periods without a frame (the plant's timer late)
   and frames without a decision; and the machine's own stalls, seen by a bare sleeper
   process (no ROS, no work) woken every 5 ms, and the late decisions they overlap.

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
import json
import os
from pathlib import Path
import shutil
import signal
import statistics
import struct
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
from swarm_ros.batched import decode_pose_array, pose_array_header  # noqa: E402
from swarm_ros.cdr import decode_pose  # noqa: E402
from swarm_ros.domains import hold_process_domain  # noqa: E402
from swarm_ros.qos import DATA_QOS  # noqa: E402
import transport_limit  # noqa: E402

TRANSPORTS = ('per_robot', 'batched')
T = 0.033
SCRIPTS = Path(__file__).resolve().parent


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
    parser.add_argument('--tail-sizes', default='1000',
                        help='sizes N of the realtime tail split (batched, timed nodes)')
    parser.add_argument('--tail-repeats', type=int, default=1,
                        help='pairs of tail runs, recorder on and off, in turn (1)')
    parser.add_argument('--recorder-nice', type=int, default=0,
                        help='also run the tail with the recorder at this nice value')
    parser.add_argument('--tail-keep', default=None,
                        help="copy the tail runs' probe files (JSON) into this folder")
    parser.add_argument('--skip-tail', action='store_true',
                        help='do not split the realtime latency')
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
    args.tail_sizes = _sizes(parser, '--tail-sizes', args.tail_sizes)
    args.limit_sizes = (list(args.lockstep_sizes) if args.limit_sizes is None
                        else _sizes(parser, '--limit-sizes', args.limit_sizes))
    args.transports = tuple(t.strip() for t in args.transports.split(',') if t.strip())
    if not args.transports or not set(args.transports) <= set(TRANSPORTS):
        parser.error(f'--transports takes {", ".join(TRANSPORTS)}, got {args.transports}')
    if args.repeats < 1:
        parser.error(f'--repeats must be >= 1, got {args.repeats}')
    if args.tail_repeats < 1:
        parser.error(f'--tail-repeats must be >= 1, got {args.tail_repeats}')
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
        # Raw, and only the stamps read: the probe shares the machine with the graph.
        self.node.create_subscription(SwitchingString, topics.SWITCHING_STRING_TOPIC,
                                      self._string, DATA_QOS, raw=True)
        if transport == 'batched':
            name = topics.qualify(topics.POSES_TOPIC)
            self.node.create_subscription(
                rclpy_type(topics.POSES_TYPE), topics.POSES_TOPIC,
                lambda data: self._pose(name, pose_array_header(data)[0]), DATA_QOS, raw=True)
        else:
            for i in range(n):
                name = topics.qualify(topics.pose_topic(i))
                self.node.create_subscription(
                    rclpy_type(topics.POSE_TYPE), topics.pose_topic(i),
                    lambda data, name=name: self._pose(name, decode_pose(data)[0]), DATA_QOS,
                    raw=True)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def _string(self, data: bytes) -> None:
        """Keep the latency of the first decision of each stamp (its header's stamp)."""
        now_ns = self.node.get_clock().now().nanoseconds
        sec, nanosec = struct.unpack_from('<iI' if data[1] == 1 else '>iI', data, 4)
        stamp = sec * 1_000_000_000 + nanosec
        self.latency.setdefault(stamp, (now_ns - stamp) * 1e-9)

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


def _cpu_seconds(pid: int) -> float:
    """Return the CPU seconds (user + system) process `pid` has used so far, or NaN."""
    try:
        with open(f'/proc/{pid}/stat', encoding='ascii') as f:
            fields = f.read().rsplit(')', 1)[1].split()
    except (OSError, IndexError):
        return float('nan')
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def _command(node: str, values: dict, timed_dir: Path | None) -> list[str]:
    """Return the command of `node`: its executable, or timed_node.py with its probes."""
    command = node_command(node, values)
    if timed_dir is None:
        return command
    return [sys.executable, str(SCRIPTS / 'timed_node.py'), node,
            str(timed_dir / f'{node}.json'), *command[1:]]


def realtime_run(n: int, transport: str, seconds: float, bag_dir: Path, *,
                 recorder: bool = True, timed_dir: Path | None = None,
                 recorder_nice: int = 0) -> dict:
    """Run the node processes in realtime for `seconds`; return the probe's figures.

    Without `recorder` the metrics node is not started (no bag figures), with
    `recorder_nice` it runs at that nice value (``nice -n``); with
    `timed_dir` the nodes run under timed_node.py, which writes its probes there, and the
    figures include the split of each decision's latency (`latency_split`). The CPU each
    process used in the window is given in percent of one core.
    """
    config = GraphConfig(num_robots=n, duration=0.0, timing_mode='realtime',
                         transport=transport, bag_dir=str(bag_dir), run_name=f'rt_{n}',
                         arena=arena_for(n))
    values = node_parameters(config)
    probe = Probe(n, transport)
    started = time.monotonic()
    nodes = (('metrics_node',) if recorder else ()) + ('controller_node', 'simulator_node')
    procs = {node: subprocess.Popen(
        (['nice', '-n', str(recorder_nice)] if node == 'metrics_node' and recorder_nice
         else []) + _command(node, values[node], timed_dir),
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) for node in nodes}
    if timed_dir is not None:
        procs['sleeper'] = subprocess.Popen(
            [sys.executable, str(SCRIPTS / 'timed_node.py'), 'sleeper',
             str(timed_dir / 'sleeper.json')],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    cpu: dict[str, float] = {}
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
        cpu0 = {node: _cpu_seconds(proc.pid) for node, proc in procs.items()}
        cpu0['probe'] = time.process_time()
        wall0 = time.monotonic()
        probe.spin_for(seconds)
        wall = time.monotonic() - wall0
        cpu = {node: 100.0 * (_cpu_seconds(proc.pid) - cpu0[node]) / wall
               for node, proc in procs.items()}
        cpu['probe'] = 100.0 * (time.process_time() - cpu0['probe']) / wall
        probe.spin_for(1.0)
    finally:
        recorded_for = time.monotonic() - started
        for proc in procs.values():
            proc.send_signal(signal.SIGINT)
        for proc in procs.values():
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
    out = {'recorder': recorder, 'recorder_nice': recorder_nice,
           'missed_per_1000': 1000.0 * (late + missing) / periods, 'late': late, 'never': missing,
           'p50_ms': 1e3 * float(np.percentile(lat, 50)),
           'p99_ms': 1e3 * float(np.percentile(lat, 99)),
           'periods': periods, 'poses_seen': len(probe.seen), 'cpu_percent': cpu,
           'load': load()}
    if timed_dir is not None:
        out['latency_split'] = latency_split(timed_dir, probe.latency, start_stamp,
                                             start_stamp + int(seconds * 1e9))
    if not recorder:
        return out
    run = read_run(bag_dir / f'rt_{n}')
    messages, _ = iter_raw_messages(bag_dir / f'rt_{n}')
    in_bag = set()
    for m in messages:
        if m.topic.endswith('/pose') or m.topic == topics.qualify(topics.POSES_TOPIC):
            decode = decode_pose if m.topic.endswith('/pose') else decode_pose_array
            in_bag.add((m.topic, decode(m.data)[0]))
    size = sum(p.stat().st_size for p in (bag_dir / f'rt_{n}').glob('*'))
    # Frames the probe saw that the bag lacks, in s from the window's start (a recorder
    # behind when stopped loses its queue's end: the window ends 1 s before the stop).
    lost = sorted((stamp - probe.window[0]) * 1e-9 for _topic, stamp in probe.seen - in_bag)
    out.update(recorded=len(probe.seen & in_bag), unrecorded_at_s=lost[:10],
               bag_mb_per_min=size / 1e6 / recorded_for * 60.0,
               compute_ms=1e3 * float(np.median(run.switching.compute_time)))
    return out


#: The parts of a decision's latency (timed_node.py's probes), in order: key, label.
SPLIT_PARTS = (
    ('plant', 'plant: stamp -> poses published'),
    ('transport', '(a) published -> callback entry (DDS + executor wait)'),
    ('decode', '(b) decode'),
    ('join', '(c) join: the pose set'),
    ('fates', "(c') join: the controller's per-robot fates"),
    ('before', '    before the decision (backlog, age)'),
    ('law', '(d) law'),
    ('shield', '(e) shield'),
    ('encode_publish', '(f) message + publish'),
    ('publish', '    of which publish (bits and string)'),
    ('stamp_to_publish', 'stamp -> decision published'),
    ('to_probe', 'published -> at the probe'),
    ('gc', 'GC in the callback'),
    ('callback', 'the frame callback, wall'),
    ('callback_cpu', 'the frame callback, CPU of its thread'),
    ('law_cpu', '(d) law, CPU'),
)


def latency_split(timed_dir: Path, probe_latency: dict[int, float], first: int,
                  last: int) -> dict:
    """Split each decision's latency, from the probes of timed_node.py, for the window.

    Returns, per part of SPLIT_PARTS, the median and p99 in ms over the decisions on
    frames stamped in [first, last], and the mean of each part over the periods whose
    stamp-to-publication latency was over 10 ms (`tail_mean_ms`, their count
    `tail_periods`), with the garbage collections in the controller and the
    controller-side deadline misses (published more than T after the stamp).
    """
    controller = json.loads((timed_dir / 'controller_node.json').read_text())
    plant = json.loads((timed_dir / 'simulator_node.json').read_text())
    plant_pub = {r['stamp']: r['pub_ns'] for r in plant['records']}
    rows: dict[str, list[float]] = {key: [] for key, _ in SPLIT_PARTS}
    for r in controller['records']:
        stamp = r.get('stamp')
        if stamp is None or 'pub_ns' not in r or not first <= stamp <= last:
            continue
        published = plant_pub.get(stamp, float('nan'))
        decode = r.get('decode', 0.0)
        take = r.get('take', 0.0)
        decide_all = r.get('decide_all', 0.0)
        decide = r.get('decide', 0.0)
        shield = r.get('shield', 0.0)
        arrived = probe_latency.get(stamp)
        part = {
            'plant': (published - stamp) * 1e-9,
            'transport': (r['entry_ns'] - published) * 1e-9,
            'decode': decode,
            'join': r.get('join', 0.0),
            'fates': take - decode - r.get('join', 0.0),
            'before': r['callback'] - take - decide_all,
            'law': decide - shield,
            'shield': shield,
            'encode_publish': decide_all - decide,
            'publish': r.get('publish', 0.0),
            'stamp_to_publish': (r['pub_ns'] - stamp) * 1e-9,
            'to_probe': (float('nan') if arrived is None
                         else arrived - (r['pub_ns'] - stamp) * 1e-9),
            'gc': r.get('gc', 0.0),
            'callback': r['callback'],
            'callback_cpu': r['callback_cpu'],
            'law_cpu': r.get('decide_cpu', 0.0) - r.get('shield_cpu', 0.0),
        }
        for key, value in part.items():
            rows[key].append(1e3 * value)
    stalls = [(end - int(gap * 1e9), end) for end, gap in
              json.loads((timed_dir / 'sleeper.json').read_text())['stalls']
              if first <= end <= last + int(T * 1e9)]
    spans: list[tuple[int, int]] = []
    for r in controller['records']:
        if r.get('stamp') is not None and 'pub_ns' in r and first <= r['stamp'] <= last:
            spans.append((r['stamp'], r['pub_ns']))
    in_stall = np.array([any(a < p and s < b for a, b in stalls) for s, p in spans],
                        dtype=bool)
    table = {key: np.array(v) for key, v in rows.items()}
    frames = sorted(s for s in plant_pub if first <= s <= last)
    gaps = np.diff(np.array(frames, dtype=np.int64)) * 1e-9
    decided = {r.get('stamp') for r in controller['records'] if 'pub_ns' in r}
    total = table['stamp_to_publish']
    tail = total > 10.0
    gcs = [(t, s) for t, s, _g in controller['gc'] if first <= t <= last]

    def pct(values: np.ndarray, q: float) -> float:
        values = values[np.isfinite(values)]
        return float(np.percentile(values, q)) if values.size else float('nan')

    return {
        'decisions': int(total.size),
        'median_ms': {k: pct(v, 50) for k, v in table.items()},
        'p99_ms': {k: pct(v, 99) for k, v in table.items()},
        'tail_periods': int(tail.sum()),
        'tail_mean_ms': {k: (float(np.nanmean(v[tail])) if tail.any() else float('nan'))
                         for k, v in table.items()},
        'controller_missed': int((total > 1e3 * T).sum()),
        # Periods without a frame (the plant's timer came more than 1.5 T late) and
        # frames without a decision (dropped as a backlog, or never decided on).
        'plant_frames': len(frames),
        'plant_skipped': int(np.maximum(0, np.round(gaps / T) - 1).sum()),
        'plant_gap_max_ms': 1e3 * float(gaps.max()) if gaps.size else float('nan'),
        'frames_undecided': sum(1 for s in frames if s not in decided),
        # The machine's own stalls (timed_node.py's sleeper: no ROS, no work), and the
        # decisions > 10 ms whose stamp-to-publication span overlaps one.
        'machine_stalls': len(stalls),
        'machine_stalled_ms': 1e-6 * sum(b - a for a, b in stalls),
        'machine_stall_max_ms': 1e-6 * max((b - a for a, b in stalls), default=0),
        'tail_in_stall': int((tail & in_stall).sum()),
        'controller_gc': {'count': len(gcs),
                          'max_ms': 1e3 * max((s for _, s in gcs), default=0.0),
                          'total_ms': 1e3 * sum(s for _, s in gcs)},
    }


def _label(row: dict) -> str:
    """Return how a tail run had the recorder: on, off, or on at a nice value."""
    if not row['recorder']:
        return 'off'
    return f'on, nice {row["recorder_nice"]}' if row['recorder_nice'] else 'on'


def tail_section(args: argparse.Namespace, tmp: Path) -> list[dict]:
    """Split the realtime latency (batched, timed nodes), recorder on and off; print it."""
    rows: list[dict] = []
    print(f'\n## Where the latency goes: realtime, batched, {args.realtime_duration:g} s '
          'per run, nodes with timing probes (scripts/timed_node.py), recorder on and off')
    for n in args.tail_sizes:
        for k in range(args.tail_repeats):
            variants = [(True, 0), (False, 0)] + ([(True, args.recorder_nice)]
                                                  if args.recorder_nice else [])
            for recorder, nice in variants[k % len(variants):] + variants[:k % len(variants)]:
                folder = tmp / f'tail_{n}_{k}_{int(recorder)}_{nice}'
                timed = folder / 'timed'
                timed.mkdir(parents=True)
                try:
                    r = realtime_run(n, 'batched', args.realtime_duration, folder,
                                     recorder=recorder, timed_dir=timed,
                                     recorder_nice=nice)
                except (RuntimeError, OSError, ValueError) as exc:
                    print(f'N={n} recorder {recorder}: {exc}', flush=True)
                    rows.append({'n': n, 'recorder': recorder, 'recorder_nice': nice,
                                 'error': str(exc)})
                    continue
                finally:
                    if args.tail_keep:
                        shutil.copytree(timed, Path(args.tail_keep) / folder.name,
                                        dirs_exist_ok=True)
                    shutil.rmtree(folder, ignore_errors=True)
                rows.append({'n': n, 'repeat': k, **r})
        # One table per repeat: its runs side by side (recorder on, off, niced).
        for k in range(args.tail_repeats):
            pair = [r for r in rows if r['n'] == n and r.get('repeat') == k]
            if len(pair) < 1:
                continue
            pair.sort(key=lambda r: (not r['recorder'], r['recorder_nice']))
            heads = ' | '.join(f'recorder {_label(r)}: median / p99 / '
                               f'mean of periods > 10 ms' for r in pair)
            print(f'\nN = {n}, pair {k + 1}')
            print(f'| part [ms] | {heads} |')
            print('|---|' + '---|' * len(pair))
            for key, label in SPLIT_PARTS:
                cells = ' | '.join(
                    f'{r["latency_split"]["median_ms"][key]:.2f} / '
                    f'{r["latency_split"]["p99_ms"][key]:.2f} / '
                    f'{r["latency_split"]["tail_mean_ms"][key]:.2f}' for r in pair)
                print(f'| {label} | {cells} |')
            for r in pair:
                split = r['latency_split']
                cpu = ', '.join(f'{node} {pct:.0f} %' for node, pct in r['cpu_percent'].items())
                print(f'recorder {_label(r)}: missed '
                      f'{r["missed_per_1000"]:.1f} /1000 ({r["late"]} late, {r["never"]} never '
                      f'of {r["periods"]}), at the probe p50 {r["p50_ms"]:.1f} ms p99 '
                      f'{r["p99_ms"]:.1f} ms; {split["tail_periods"]} of {split["decisions"]} '
                      f'decisions > 10 ms; {split["plant_frames"]} frames, '
                      f'{split["plant_skipped"]} periods without one (longest gap '
                      f'{split["plant_gap_max_ms"]:.0f} ms), {split["frames_undecided"]} '
                      f'without a decision; {split["machine_stalls"]} stalls of the machine '
                      f'> 20 ms (a bare sleeper; {split["machine_stalled_ms"]:.0f} ms in all, '
                      f'longest {split["machine_stall_max_ms"]:.0f} ms) overlap '
                      f'{split["tail_in_stall"]} of the decisions > 10 ms; '
                      f'controller GC {split["controller_gc"]["count"]} '
                      f'runs, max {split["controller_gc"]["max_ms"]:.1f} ms; CPU (% of a core) '
                      f'{cpu}; load {r["load"]}'
                      + (f'; recorded {r["recorded"]} of {r["poses_seen"]} frames'
                         if r['recorder'] else ''), flush=True)
    return rows


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its tables; return the exit code."""
    args = parse_args(argv)
    hold_process_domain()
    load_start = load()
    print(f'# bench_transport  python {sys.version.split()[0]}  cpus {os.cpu_count()}  '
          f'load {load_start}  ROS_DOMAIN_ID={os.environ.get("ROS_DOMAIN_ID")}', flush=True)
    lockstep_rows: list[dict] = []
    realtime_rows: list[dict] = []
    tail_rows: list[dict] = []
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
        if not args.skip_tail:
            tail_rows = tail_section(args, tmp)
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
            'tail': tail_rows, 'limit': limits}))
    return 0


if __name__ == '__main__':
    sys.exit(main())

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

"""Run one graph node as its executable does, with timing probes (for bench_transport).

``python timed_node.py NODE OUT.json --ros-args ...`` starts NODE (controller_node,
simulator_node or metrics_node) in this process through its own ``main``, after wrapping
some of its methods in this process only (the node's code is unchanged), and writes what
they measured to OUT.json when the node exits (SIGINT):

- controller_node, per decision on a pose frame: the frame's stamp and the wall time
  (ns, the clock the realtime plant stamps with) at the entry of the frame callback
  and after the decision was published; the seconds spent decoding the frames
  (``PoseIntake.frame``), joining them (``PoseIntake.offer_frame``, and the node's
  per-robot fates: ``_take_frame`` minus decoding), before the decision, in the law
  (``decide`` minus the shield), in the shield (``swarm_core.strategies.apply_shield``),
  building the SwitchingString and publishing the bits and the string (``_publish``),
  and in garbage collection inside the callback;
- simulator_node, per step: the stamp and the wall time once its poses are published,
  and the wall time at the entry of each timer step (``PlantNode._advance``), its wall
  and CPU seconds;
- every node: each garbage collection's wall time and duration (``gc.callbacks``);
- ``sleeper`` (no node): the stalls of the machine itself, see `sleeper`.

Each controller part is timed in wall seconds and in the thread's CPU seconds (key
``_cpu``): where wall exceeds CPU the process waited (another process had the core).
With TIMED_NODE_PROFILE=PREFIX set, the node also runs under cProfile and writes
PREFIX.NODE.prof.

Timing calls cost about 0.1 us each; nothing else changes.
"""

from __future__ import annotations

import gc
import json
import os
import signal
import sys
import time
from typing import Any, Callable

perf = time.perf_counter
#: Per decision (controller) or per step (plant).
RECORDS: list[dict[str, Any]] = []
#: (wall ns at the start, seconds, generation) of each collection.
GC_PAUSES: list[tuple[int, float, int]] = []
#: The plant's steps: (wall ns at the entry, seconds, CPU seconds) of each `_advance`.
ADVANCES: list[tuple[int, float, float]] = []
_current: dict[str, Any] = {}
_gc_start = [0.0, 0]


def _on_gc(phase: str, info: dict) -> None:
    if phase == 'start':
        _gc_start[0], _gc_start[1] = perf(), time.time_ns()
        return
    took = perf() - _gc_start[0]
    GC_PAUSES.append((_gc_start[1], took, int(info.get('generation', -1))))
    if _current:
        _current['gc'] = _current.get('gc', 0.0) + took


def _timed(key: str, func: Callable) -> Callable:
    """Return `func`, adding its seconds (wall, and CPU as `key`_cpu) to the record."""
    cpu_key = key + '_cpu'

    def wrapper(*args, **kwargs):
        start, start_cpu = perf(), time.thread_time()
        try:
            return func(*args, **kwargs)
        finally:
            if _current:
                _current[key] = _current.get(key, 0.0) + perf() - start
                _current[cpu_key] = (_current.get(cpu_key, 0.0) + time.thread_time()
                                     - start_cpu)
    wrapper.__name__ = getattr(func, '__name__', key)
    wrapper.__doc__ = func.__doc__
    return wrapper


def _patch_controller() -> Callable[[list[str]], int]:
    from swarm_clf_controller import controller_node as cn
    import swarm_core.strategies as strategies
    from swarm_ros import pose_intake
    from swarm_ros.batched import pose_array_header
    from swarm_ros.messages import ns_from_time

    node_class = cn.ControllerNode
    on_frame = node_class._on_pose_frame
    publish = node_class._publish

    def timed_on_frame(self, data: bytes) -> None:
        entry_ns = time.time_ns()
        start, start_cpu = perf(), time.thread_time()
        _current.clear()
        _current.update(entry_ns=entry_ns, frame_stamp=pose_array_header(data)[0])
        try:
            on_frame(self, data)
        finally:
            record = dict(_current, callback=perf() - start,
                          callback_cpu=time.thread_time() - start_cpu)
            _current.clear()
            RECORDS.append(record)

    def timed_publish(self, msg) -> None:
        start = perf()
        try:
            publish(self, msg)
        finally:
            if _current:
                _current['publish'] = perf() - start
                _current['pub_ns'] = time.time_ns()
                _current['stamp'] = ns_from_time(msg.header.stamp)

    node_class._on_pose_frame = timed_on_frame
    node_class._publish = timed_publish
    node_class._take_frame = _timed('take', node_class._take_frame)
    node_class._decide = _timed('decide_all', node_class._decide)
    pose_intake.PoseIntake.frame = _timed('decode', pose_intake.PoseIntake.frame)
    pose_intake.PoseIntake.offer_frame = _timed('join', pose_intake.PoseIntake.offer_frame)
    cn.decide = _timed('decide', cn.decide)
    strategies.apply_shield = _timed('shield', strategies.apply_shield)
    return cn.main


def _patch_simulator() -> Callable[[list[str]], int]:
    from swarm_kinematic_sim import simulator_node
    from swarm_ros import transport

    publish = transport.PoseOutput.publish

    def timed_publish(self, poses, t_ns: int, frame_id: str = 'world') -> None:
        start = perf()
        publish(self, poses, t_ns, frame_id)
        RECORDS.append({'stamp': int(t_ns), 'pub_ns': time.time_ns(),
                        'publish': perf() - start})

    transport.PoseOutput.publish = timed_publish
    from swarm_ros import plant
    advance = plant.PlantNode._advance

    def timed_advance(self) -> None:
        entry_ns, start, start_cpu = time.time_ns(), perf(), time.thread_time()
        advance(self)
        ADVANCES.append((entry_ns, perf() - start, time.thread_time() - start_cpu))

    plant.PlantNode._advance = timed_advance
    return simulator_node.main


def _patch_recorder() -> Callable[[list[str]], int]:
    from swarm_recorder import metrics_node
    return metrics_node.main


PATCHES = {'controller_node': _patch_controller, 'simulator_node': _patch_simulator,
           'metrics_node': _patch_recorder}


def sleeper(out: str, nap: float = 0.005, stall: float = 0.02) -> int:
    """Sleep `nap` s at a time until SIGINT; write each wake-up later than `stall` s.

    No ROS, no work: the stalls it sees are the machine's (the VM's CPUs not running
    this process), not the graph's. Written as (wall ns at the wake-up, seconds since
    the previous one) to `out`.
    """
    # SIGINT ends it even where it was started with SIGINT ignored (a background job).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    stalls: list[tuple[int, float]] = []
    last = perf()
    try:
        while True:
            time.sleep(nap)
            now = perf()
            if now - last > stall:
                stalls.append((time.time_ns(), now - last))
            last = now
    except KeyboardInterrupt:
        pass
    with open(out, 'w', encoding='utf-8') as f:
        json.dump({'node': 'sleeper', 'nap': nap, 'stalls': stalls}, f)
    return 0


def main(argv: list[str]) -> int:
    """Run argv[0] (a node) with probes; write them to argv[1]; argv[2:] go to the node."""
    node, out, rest = argv[0], argv[1], argv[2:]
    if node == 'sleeper':
        return sleeper(out)
    node_main = PATCHES[node]()
    gc.callbacks.append(_on_gc)
    profile_to = os.environ.get('TIMED_NODE_PROFILE', '')
    profiler = None
    if profile_to:
        import cProfile
        profiler = cProfile.Profile()
        profiler.enable()
    code = 1
    try:
        code = node_main([node, *rest])
    finally:
        if profiler is not None:
            profiler.disable()
            profiler.dump_stats(f'{profile_to}.{node}.prof')
        gc.callbacks.remove(_on_gc)
        with open(out, 'w', encoding='utf-8') as f:
            json.dump({'node': node, 'records': RECORDS, 'gc': GC_PAUSES,
                       'advances': ADVANCES}, f)
    return code


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))

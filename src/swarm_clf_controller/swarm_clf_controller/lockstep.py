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

"""Run the three nodes in one process, on one executor, in lockstep (thin glue).

This is the node graph itself (simulator_node, controller_node, metrics_node, talking
over DDS topics in a context of their own), not a re-implementation: the experiment
runner and the in-process tests use it to go as fast as the CPU allows.
"""

from __future__ import annotations

from dataclasses import dataclass
import time
from typing import Callable, Sequence

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter
from swarm_clf_controller.controller_node import ControllerNode
from swarm_clf_controller.metrics_node import MetricsNode
from swarm_kinematic_sim.executors import make_executor
from swarm_kinematic_sim.params import SwarmParams
from swarm_kinematic_sim.simulator_node import SimulatorNode


#: pose_timeout of the controller and the metrics node in lockstep runs [s].
LOCKSTEP_POSE_TIMEOUT = 5.0


@dataclass(frozen=True)
class GraphRun:
    """Outcome of one lockstep run through the graph."""

    bag_path: str | None
    steps: int
    wall_time: float
    final_metrics: object | None
    decisions: int


def _overrides(values: dict) -> list[Parameter]:
    return [Parameter(k, value=v) for k, v in values.items()]


def run_graph(*, num_robots: int = 6, duration: float = 40.0, strategy: str = 'clf_ca',
              seed: int = 1, params: SwarmParams | None = None,
              initial_poses: Sequence[float] | np.ndarray | None = None,
              target: tuple[float, float] | None = None, record: bool = True,
              bag_dir: str = 'bags', run_name: str = 'run',
              progress: Callable[[int, int], None] | None = None,
              wall_timeout: float = 600.0, domain_id: int | None = None,
              log_level: str = 'info',
              arena: tuple[float, float] = (3.2, 2.0)) -> GraphRun:
    """Run simulator, controller and metrics nodes in lockstep until `duration`.

    Args:
        num_robots: N.
        duration: Simulated time [s]; the run has round(duration / T) steps.
        strategy: Controller strategy (clf, clf_ca, clf_track, sa).
        seed: Seed of the random initial poses (ignored with `initial_poses`).
        params: Robot and CLF parameters (default: Table 1).
        initial_poses: Explicit poses (N, 3) or flat [x0, y0, th0, ...].
        target: clf_track target point [m].
        record: Write a bag under `bag_dir/run_name`.
        bag_dir: Folder of the bags.
        run_name: Name of this run's bag folder.
        progress: Called as progress(step, total_steps) once per step.
        wall_timeout: Give up (RuntimeError) after this many wall seconds.
        domain_id: ROS domain of this run (default: ROS_DOMAIN_ID); parallel runs on one
            machine need one each, or their topics would mix.
        arena: Width and height of the initial-position rectangle [m].
        log_level: ROS log level of the three nodes (e.g. 'warn' for batch runs).

    Returns:
        A GraphRun with the bag path and the metrics message of the final step.

    """
    params = params or SwarmParams()
    common = dict(params.to_dict(), num_robots=num_robots)
    # In lockstep nothing is ever late for good: a pose set may wait long (a loaded
    # machine), and it must, or a robot would get mode 0 and the run would differ.
    strat = {'strategy': strategy, 'pose_timeout': LOCKSTEP_POSE_TIMEOUT}
    if target is not None:
        strat.update(target_x=float(target[0]), target_y=float(target[1]))
    sim_values = dict(common, seed=seed, timing_mode='lockstep', duration=duration,
                      min_subscribers=2, start_delay=0.0, arena_width=float(arena[0]),
                      arena_height=float(arena[1]))
    if initial_poses is not None:
        sim_values['initial_poses'] = [float(v) for v in np.ravel(initial_poses)]
    context = Context()
    rclpy.init(context=context, domain_id=domain_id,
               args=['--ros-args', '--log-level', log_level])
    nodes = []
    start = time.perf_counter()
    try:
        metrics = MetricsNode(context=context, parameter_overrides=_overrides(dict(
            common, **strat, record=record, bag_dir=bag_dir, run_name=run_name,
            stop_after=duration)))
        nodes.append(metrics)
        controller = ControllerNode(context=context,
                                    parameter_overrides=_overrides(dict(common, **strat)))
        nodes.append(controller)
        sim = SimulatorNode(context=context, parameter_overrides=_overrides(sim_values))
        nodes.append(sim)
        executor = make_executor(context)
        for node in nodes:
            executor.add_node(node)
        total = sim.final_step
        last = -1
        while not (sim.done and metrics.done):
            executor.spin_once(timeout_sec=0.05)
            if progress is not None and sim.k != last:
                last = sim.k
                progress(sim.k, total)
            if time.perf_counter() - start > wall_timeout:
                raise RuntimeError(
                    f'lockstep run {run_name} stalled at step {sim.k} of {total} '
                    f'after {wall_timeout} s')
        final = metrics.last_metrics
        bag_path = metrics.bag_path
        metrics.close()
        return GraphRun(bag_path, sim.k, time.perf_counter() - start, final,
                        controller.decisions)
    finally:
        for node in nodes:
            if isinstance(node, MetricsNode):
                node.close()
            node.destroy_node()
        rclpy.try_shutdown(context=context)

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

This is the node graph itself (the plant, controller_node and metrics_node, talking over
DDS topics in a context of their own), not a re-implementation: the experiment runner
and the in-process tests use it to go as fast as the CPU allows. The plant is
`GraphConfig.plant`, any installed plant (entry points ``swarm_clf.plants``, see
`swarm_ros.plant_registry`): simulator_node, robotarium_plant (rps, imported only when
asked for) or one of another package.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
import time
from typing import Any, Callable, Sequence

import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.task import Future
from swarm_bringup.graph import GraphConfig, node_parameters, run_timeout
from swarm_clf_controller.controller_node import ControllerNode
from swarm_interfaces.msg import SwarmMetrics
from swarm_recorder.metrics_node import MetricsNode
from swarm_ros.executors import make_executor
from swarm_ros.plant import PlantNode
from swarm_ros.plant_registry import find_plant

IDLE_SLICE_S = 0.005
"""Wall time [s] an idle executor waits before run_graph looks at the run again (its end,
progress and wall timeout); about this much wall time is lost at the run's end."""


@dataclass(frozen=True)
class GraphRun:
    """Outcome of one lockstep run through the graph.

    Attributes:
        bag_path: The bag of the run, or None without recording.
        steps: Steps the plant took.
        wall_time: Wall time of the run [s].
        final_metrics: The metrics message of the final step, or None.
        decisions: Decisions the controller took.
        plant_info: The plant's description of the run at its end (what it publishes on
            swarm/simulator_info; robotarium_plant's holds rps's error counts).

    """

    bag_path: str | None
    steps: int
    wall_time: float
    final_metrics: SwarmMetrics | None
    decisions: int
    plant_info: dict


def plant_class(plant: str) -> Callable[..., PlantNode]:
    """Return the node class of the installed plant `plant` (its entry point's record).

    Raises:
        swarm_core.params.SwarmClfError: No plant of that name is installed.
        TypeError: Its class is not a `swarm_ros.plant.PlantNode`.

    """
    cls = find_plant(plant).load_class()
    if not (isinstance(cls, type) and issubclass(cls, PlantNode)):
        raise TypeError(f'plant {plant}: {cls!r} is not a swarm_ros.plant.PlantNode')
    return cls


def _wake_on_step(sim: PlantNode) -> list[Future]:
    """Have `sim` complete the future in the returned list each time it publishes a step.

    The list's holder replaces a completed future with a new one before it spins again.
    """
    stepped = [Future()]

    def wake() -> None:
        if not stepped[0].done():
            stepped[0].set_result(sim.k)

    sim.step_published = wake
    return stepped


def run_graph(config: GraphConfig, *,
              progress: Callable[[int, int | None], None] | None = None,
              wall_timeout: float | None = None, domain_id: int | None = None,
              log_level: str = 'info',
              extra_nodes: Sequence[Callable[[Context, dict[str, dict[str, Any]]], Node]] = ()
              ) -> GraphRun:
    """Run the plant, controller and metrics nodes in lockstep for `config.duration`.

    Args:
        config: The run; its lockstep timing is forced and, in one process where
            discovery is immediate, no start delay is needed.
        progress: Called as progress(step, total_steps) once per step (total_steps
            None: the run has no planned end).
        wall_timeout: Give up (RuntimeError, naming what each node waits for) after this
            many wall seconds (default: scaled with the run, `run_timeout`).
        domain_id: ROS domain of this run (default: ROS_DOMAIN_ID); parallel runs on one
            machine need one each, or their topics would mix.
        log_level: ROS log level of the three nodes (e.g. 'warn' for batch runs).
        extra_nodes: Further nodes of the graph (e.g. swarm_robots' cmd_vel_adapter
            between the controller and a plant with command_input cmd_vel): each is
            called with the run's context and `node_parameters`' values, after the
            recorder and the controller and before the plant, and its node spins with
            them and is closed with them.

    Returns:
        A GraphRun with the bag path, the metrics message of the final step and the
        plant's description of the run.

    Raises:
        swarm_core.params.SwarmClfError: A bad run (from `node_parameters` or a node).
        RuntimeError: The run stalled past `wall_timeout`.

    """
    values = node_parameters(dataclasses.replace(config, timing_mode='lockstep',
                                                 start_delay=0.0))
    make_plant = plant_class(config.plant)
    overrides = {node: [Parameter(k, value=v) for k, v in params.items()]
                 for node, params in values.items()}
    context = Context()
    rclpy.init(context=context, domain_id=domain_id,
               args=['--ros-args', '--log-level', log_level])
    nodes: list[Node] = []
    start = time.perf_counter()
    try:
        metrics = MetricsNode(context=context, namespace=config.namespace,
                              parameter_overrides=overrides['metrics_node'])
        nodes.append(metrics)
        controller = ControllerNode(context=context, namespace=config.namespace,
                                    parameter_overrides=overrides['controller_node'])
        nodes.append(controller)
        for make in extra_nodes:
            nodes.append(make(context, values))
        sim = make_plant(context=context, namespace=config.namespace,
                         parameter_overrides=overrides[config.plant])
        nodes.append(sim)
        executor = make_executor(context)
        for node in nodes:
            executor.add_node(node)
        total = sim.final_step
        last = -1
        if wall_timeout is None:
            wall_timeout = run_timeout(config.duration, config.num_robots)
        # One executor call runs every callback up to the next step, without coming back
        # to Python between them (a spin_once each cost about 25 calls a step): the plant
        # completes `stepped` as it publishes a step, and an idle executor returns after
        # IDLE_SLICE_S (a stall, or the run's end).
        stepped = _wake_on_step(sim)
        while not (sim.done and metrics.done):
            executor.spin_until_future_complete(stepped[0], timeout_sec=IDLE_SLICE_S)
            if stepped[0].done():
                stepped[0] = Future()
            if progress is not None and sim.k != last:
                last = sim.k
                progress(sim.k, total)
            if time.perf_counter() - start > wall_timeout:
                raise RuntimeError(
                    f'lockstep run {config.run_name} did not finish within '
                    f'{wall_timeout:.0f} s: simulator {sim.waiting_for()}; controller at '
                    f'decision {controller.decisions}; recorder {metrics.waiting_for()}')
        final = metrics.last_metrics
        bag_path = metrics.bag_path
        metrics.close()
        return GraphRun(bag_path, sim.k, time.perf_counter() - start, final,
                        controller.decisions, sim.info())
    finally:
        for node in nodes:
            close = getattr(node, 'close', None)
            if close is not None:
                close()
            node.destroy_node()
        rclpy.try_shutdown(context=context)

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

"""The composition of the swarm graph: which node runs, from where, with which values.

`GraphConfig` describes one run of the whole graph (swarm, strategy, seed, duration,
plant, bag), `node_parameters` says which value each node gets for it and `node_command`
starts a node as ``ros2 run`` would. make demo, the lockstep runner, the experiment
runner and the tests all start the graph through these.

Each node package owns its parameter table (swarm_clf_controller.specs,
swarm_recorder.specs, swarm_robots.specs); `node_specs` looks a node's up. The plant is
any installed plant package, found through the entry-point group ``swarm_clf.plants``
(`swarm_ros.plant_registry`): simulator_node (swarm_kinematic_sim) and robotarium_plant
(swarm_robotarium) are two of them, and nothing here names either. `NODES` and
`PACKAGES` (computed on each access, so a plant installed later is in them) list the
nodes of the graph and the package of each.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

from rcl_interfaces.msg import ParameterType
from swarm_clf_controller import specs as controller_specs
from swarm_core.initial import ARENA_HEIGHT, ARENA_WIDTH
from swarm_core.links import LinkConfig
from swarm_core.params import SwarmParams
from swarm_recorder import specs as recorder_specs
from swarm_robots import specs as robots_specs
from swarm_robots.specs import ADAPTER_SHARED
from swarm_ros.plant_registry import find_plant, Plant, plants
from swarm_ros.ros_params import Spec
from swarm_ros.topics import check_namespace
from swarm_ros.wiring import (
    LOCKSTEP_POSE_TIMEOUT, parameter_file, PLANT_SPECS, POSE_TIMEOUT, robot_params,
    ROBOT_SPECS, ros_arguments, TIMING_MODES)

__all__ = [
    'ADAPTER_SHARED', 'GraphConfig', 'LOCKSTEP_POSE_TIMEOUT', 'ROBOT_SPECS', 'TIMING_MODES',
    'node_command', 'node_packages', 'node_parameters', 'node_specs', 'parameter_file',
    'Plant', 'plants', 'robot_params', 'run_timeout', 'ros_arguments',
]

#: The nodes of the graph other than its plant, with their package and table.
_LISTENERS: dict[str, tuple[str, Callable[[str], dict[str, Spec]]]] = {
    'metrics_node': ('swarm_recorder', recorder_specs.node_specs),
    'controller_node': ('swarm_clf_controller', controller_specs.node_specs),
    'markers_node': ('swarm_clf_controller', controller_specs.node_specs),
    'cmd_vel_adapter': ('swarm_robots', robots_specs.node_specs),
}
_REPLAY = ('replay_node', 'swarm_recorder', recorder_specs.node_specs)


def node_packages() -> dict[str, str]:
    """Return the package of each node of the graph, in start order.

    The listeners (recorder, controller, markers, adapter) before the plants that talk
    (every installed one, by name), then the replay node.
    """
    out = {node: package for node, (package, _) in _LISTENERS.items()}
    out.update((name, plant.package) for name, plant in plants().items())
    out[_REPLAY[0]] = _REPLAY[1]
    return out


def __getattr__(name: str) -> Any:
    # NODES and PACKAGES follow the installed plants (PEP 562).
    if name == 'NODES':
        return tuple(node_packages())
    if name == 'PACKAGES':
        return node_packages()
    raise AttributeError(f'module {__name__!r} has no attribute {name!r}')


def node_specs(node: str) -> dict[str, Spec]:
    """Return every parameter `node` declares (its package's table).

    Raises:
        KeyError: `node` is neither a node of the graph nor an installed plant.

    """
    if node in _LISTENERS:
        return _LISTENERS[node][1](node)
    if node == _REPLAY[0]:
        return _REPLAY[2](node)
    found = plants()
    if node not in found:
        raise KeyError(f'no node {node!r}: not one of {", ".join(node_packages())}')
    return dict(found[node].specs)


@dataclass(frozen=True)
class GraphConfig:
    """One run of the whole graph (plant, controller and metrics nodes).

    Attributes:
        num_robots: N.
        strategy: Controller strategy (clf, clf_ca, clf_track, sa).
        shield: The controller's collision shield (clf_ca, clf_track); False: the paper's
            exact law.
        seed: Seed of the random initial poses (ignored with `initial_poses`).
        duration: Simulated time [s]; the run has round(duration / T) steps.
        params: Robot model (default: Table 1). A named robot profile is
            ``swarm_core.profiles.profile_params(name)``; every node gets these values
            (`node_parameters`), over the parameter file's.
        target: clf_track target point [m], or None.
        initial_poses: Explicit initial poses, flat [x0, y0, th0, ...], or None.
        arena: Width and height of the initial-position rectangle [m].
        timing_mode: 'lockstep' or 'realtime'.
        record: Whether the metrics node writes a bag.
        bag_dir: Folder of the bags.
        run_name: Name of this run's bag folder.
        start_delay: Lockstep: wall time between discovery and step 0 [s] (0 in one
            process, where discovery is immediate).
        namespace: ROS namespace of the whole graph ('/' or e.g. '/lab1'): two graphs in
            two namespaces share a domain without mixing.
        transport: 'per_robot', 'batched' or 'both' (see swarm_ros.topics.TRANSPORTS).
        plant: The node that publishes the poses and applies the bits: the name of an
            installed plant (`swarm_ros.plant_registry.plants`), e.g. simulator_node
            (its initial poses uniform in `arena`) or robotarium_plant (rps; initial
            poses uniform in the Robotarium arena, whose size `arena` must then be).
            The plant's record turns this config into its own values.
        barrier_certificate: For a plant with barrier certificates (robotarium_plant:
            rps's, swarm_robotarium.specs.BARRIER_CERTIFICATES); 'none' with any plant.
        safety_radius: The certificate's safety radius [m], or None: the plant's default.
        bounds: The controller's shield rectangle (xmin, xmax, ymin, ymax) [m], or None.
        bounds_margin: Distance the shield keeps the centres from `bounds` [m].
        links: The controller's imperfect links (`swarm_core.links.LinkConfig`: delay,
            loss and noise per direction, compensation, seed), or None: ideal.
        plant_options: Further values of the plant's own parameters (checked against
            its table), over those its record derives from this config.
        controller_options: Further values of controller_node's parameters (checked
            against its table), e.g. shield_margin and plant_latency for a plant with
            late, noisy poses; over those derived from this config.

    """

    num_robots: int = 6
    strategy: str = 'clf_ca'
    shield: bool = True
    seed: int = 1
    duration: float = 40.0
    params: SwarmParams = field(default_factory=SwarmParams)
    target: tuple[float, float] | None = None
    initial_poses: tuple[float, ...] | None = None
    arena: tuple[float, float] = (ARENA_WIDTH, ARENA_HEIGHT)
    timing_mode: str = 'lockstep'
    record: bool = True
    bag_dir: str = 'bags'
    run_name: str = 'run'
    start_delay: float = PLANT_SPECS['start_delay'].default
    namespace: str = '/'
    transport: str = 'per_robot'
    plant: str = 'simulator_node'
    barrier_certificate: str = 'none'
    safety_radius: float | None = None
    bounds: tuple[float, float, float, float] | None = None
    bounds_margin: float = 0.0
    links: LinkConfig | None = None
    plant_options: Mapping[str, Any] = field(default_factory=dict)
    controller_options: Mapping[str, Any] = field(default_factory=dict)


#: Wall time every graph run gets on top of its steps: start-up, discovery, closing [s].
RUN_START_ALLOWANCE_S = 90.0

#: Wall seconds a lockstep step of N <= 50 robots may take, at most, on a loaded 2-core
#: machine (it takes about 4 ms on an idle one in four processes).
LOCKSTEP_STEP_ALLOWANCE_S = 0.1


def run_timeout(duration: float, num_robots: int, timing_mode: str = 'lockstep') -> float:
    """Return the wall time a runner gives one graph run before it stops it [s].

    It scales with the run: the steps (duration / T at Table 1's T), times an allowance
    per step that grows with N above 50 robots, plus the simulated duration itself in
    realtime, plus RUN_START_ALLOWANCE_S.
    """
    steps = max(duration, 0.0) / SwarmParams().T
    per_step = LOCKSTEP_STEP_ALLOWANCE_S * max(1.0, num_robots / 50.0)
    realtime = duration if timing_mode == 'realtime' else 0.0
    return RUN_START_ALLOWANCE_S + realtime + steps * per_step


def node_parameters(config: GraphConfig) -> dict[str, dict[str, Any]]:
    """Return the parameter values of the plant, controller, metrics and markers nodes.

    The plant's are under its name, `config.plant`. The values are typed as each node
    declares them (floats for double parameters), so they can go in as
    ``parameter_overrides`` or on a command line (`ros_arguments`). Parameters the run
    does not determine keep the defaults of config/swarm.yaml.

    Raises:
        SwarmClfError: A plant that is not installed, or a run the plant's record
            refuses (e.g. a barrier certificate for simulator_node, or an `arena` other
            than the Robotarium's for robotarium_plant).

    """
    robot = dict(config.params.to_dict(), num_robots=config.num_robots,
                 transport=config.transport)
    lockstep = config.timing_mode == 'lockstep'
    pose_timeout = LOCKSTEP_POSE_TIMEOUT if lockstep else POSE_TIMEOUT.default
    plant = _plant_parameters(config, robot)
    controller = dict(robot, strategy=config.strategy, shield=config.shield,
                      pose_timeout=pose_timeout)
    if lockstep and config.record:
        # The recorder must hold the first decisions too, not only the plant's poses.
        controller['wait_for'] = ['metrics_node']
    if config.target is not None:
        controller.update(target_x=config.target[0], target_y=config.target[1])
    if config.bounds is not None:
        controller.update(bounds=list(config.bounds), bounds_margin=config.bounds_margin)
    if config.links is not None:
        controller.update(config.links.to_parameters())
    controller.update(config.controller_options)
    metrics = dict(robot, pose_timeout=pose_timeout, record=config.record,
                   bag_dir=config.bag_dir, run_name=config.run_name)
    markers = dict(robot, pose_timeout=pose_timeout)
    if config.target is not None:
        markers.update(target_x=config.target[0], target_y=config.target[1])
    out = {'metrics_node': metrics, 'controller_node': controller, 'markers_node': markers,
           config.plant: plant}
    return {node: _typed(node, values) for node, values in out.items()}


def _plant_parameters(config: GraphConfig, robot: dict[str, Any]) -> dict[str, Any]:
    """Return the values of `config.plant` (see `node_parameters`)."""
    record = find_plant(config.plant)
    plant = dict(robot, seed=config.seed, timing_mode=config.timing_mode,
                 duration=config.duration, start_delay=config.start_delay)
    plant.update(record.graph_parameters(config))
    if config.initial_poses is not None:
        plant['initial_poses'] = list(config.initial_poses)
    plant.update(config.plant_options)
    return plant


def _typed(node: str, values: dict[str, Any]) -> dict[str, Any]:
    specs = node_specs(node)
    unknown = sorted(set(values) - set(specs))
    if unknown:
        raise KeyError(f'{node} declares no parameter {", ".join(unknown)}')
    out = {}
    for name, value in values.items():
        spec = specs[name]
        if spec.array_type == ParameterType.PARAMETER_DOUBLE_ARRAY:
            value = [float(v) for v in value]
        elif isinstance(spec.default, float):
            value = float(value)
        out[name] = value
    return out


def node_command(node: str, values: Mapping[str, Any] | None = None,
                 namespace: str = '/') -> list[str]:
    """Return the command line that starts `node` as ``ros2 run`` would.

    The installed executable, the namespace (``-r __ns:=`` unless '/'), the parameter
    file, then ``-p`` for each of `values` (which take precedence over the file).
    """
    from ament_index_python.packages import get_package_prefix
    package = node_packages()[node]
    exe = Path(get_package_prefix(package)) / 'lib' / package / node
    ns = [] if check_namespace(namespace) == '/' else ['-r', f'__ns:={namespace}']
    return [str(exe), '--ros-args', *ns, '--params-file', str(parameter_file()),
            *ros_arguments(values or {})]

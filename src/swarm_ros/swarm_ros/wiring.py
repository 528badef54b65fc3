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

"""The parameter tables every swarm node shares, and the values a graph passes them.

swarm_ros holds the machinery (`swarm_ros.ros_params.Spec`) and the shared tables; each
node package holds its own table (swarm_kinematic_sim.specs, swarm_clf_controller.specs,
swarm_recorder.specs, swarm_robots.specs, swarm_robotarium.specs), and swarm_bringup.graph
composes the graph from them. Here:

- `ROBOT_SPECS`, the parameters every swarm node shares: the robot model of Table 1
  (from the core's `swarm_core.params.PARAMETER_INFO`), ``num_robots``,
  ``robot_prefix`` and ``transport``. They are the ``/**`` section of
  ``config/swarm.yaml``;
- `PLANT_SPECS`, the parameters of the plant protocol (`swarm_ros.plant`) that every
  plant declares, and `plant_specs`, a plant's full table;
- the pose-intake parameters the controller, the recorder and the markers share
  (`POSE_TIMEOUT`, `MAX_STAMP_JUMP`, `POSE_TYPE`, `POSE_QOS`, `DECIDE_ON`,
  `MAX_POSE_AGE`, `EXTRAPOLATE`);
- `robot_params`, `ros_arguments` and `parameter_file`.

Plants are found through the entry-point group ``swarm_clf.plants``
(`swarm_ros.plant_registry`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import fields
import json
from pathlib import Path
from typing import Any, Mapping

from rcl_interfaces.msg import ParameterType
from swarm_core.params import PARAMETER_INFO, SwarmParams
from swarm_ros.ros_params import Spec
from swarm_ros.topics import TRANSPORTS

__all__ = [
    'DECIDE_ON', 'EXTRAPOLATE', 'LOCKSTEP_POSE_TIMEOUT', 'MAX_POSE_AGE', 'MAX_STAMP_JUMP',
    'PLANT_SPECS', 'POSE_QOS', 'POSE_QOS_CHOICES', 'POSE_TIMEOUT', 'POSE_TYPE', 'POSE_TYPES',
    'ROBOT_SPECS', 'TIMING_MODES', 'WAIT_FOR', 'node_table', 'parameter_file', 'plant_specs',
    'robot_params', 'ros_arguments',
]

#: Timing modes of the plant protocol.
TIMING_MODES = ('lockstep', 'realtime')

#: The nodes a lockstep plant waits for, by name, before step 0.
WAIT_FOR = ('controller_node', 'metrics_node')

#: pose_timeout of the controller and the metrics node in lockstep runs [s]: a pose set
#: may wait long on a loaded machine, and it must, or a robot would get mode 0 and the
#: run would differ from the core's.
LOCKSTEP_POSE_TIMEOUT = 5.0


def _robot_specs() -> dict[str, Spec]:
    defaults = SwarmParams()
    specs = {}
    for info in PARAMETER_INFO.values():
        text = f'{info.description} [{info.unit}]' if info.unit else info.description
        specs[info.name] = Spec(getattr(defaults, info.name), f'{text}; rule: {info.constraint}',
                                info.minimum, info.maximum, choices=info.choices or None,
                                rule=info.constraint)
    specs['num_robots'] = Spec(6, 'Number of robots N', 2, 10_000, read_only=True)
    specs['robot_prefix'] = Spec(
        'robot', 'Namespace prefix of the robot topics (/<prefix>_<i>/...)', read_only=True)
    specs['transport'] = Spec(
        'per_robot', 'How poses and bits travel: per_robot (<prefix>_<i>/pose and /mode), '
        'batched (swarm/poses PoseArray and swarm/modes ModeFrame, one frame per step) or '
        'both', choices=TRANSPORTS, read_only=True)
    return specs


#: Parameters every swarm node shares (the '/**' section of config/swarm.yaml).
ROBOT_SPECS: dict[str, Spec] = _robot_specs()

#: The plant protocol's parameters (`swarm_ros.plant`), which every plant declares.
PLANT_SPECS: dict[str, Spec] = {
    'seed': Spec(1, 'Seed of the random initial poses', 0, 2**31 - 1, read_only=True),
    'initial_poses': Spec(
        (), 'Explicit initial poses [x0, y0, theta0, x1, ...] in m, m, rad (3 N values); '
        'empty: random poses from seed', read_only=True,
        array_type=ParameterType.PARAMETER_DOUBLE_ARRAY),
    'timing_mode': Spec('lockstep', 'Timing: lockstep (as fast as the controller answers, '
                        'with /clock) or realtime (wall-clock timer at T)',
                        choices=TIMING_MODES, read_only=True),
    'duration': Spec(40.0, 'Simulated time to run before the node exits [s]; 0 = forever',
                     0.0, 1e7),
    'wait_for': Spec(WAIT_FOR, 'Lockstep: the nodes (by name, in this namespace) that must '
                     'be matched on every pose and bit topic before step 0: the controller '
                     'and the recorder; empty: once the bits have a writer', read_only=True,
                     array_type=ParameterType.PARAMETER_STRING_ARRAY),
    'start_timeout': Spec(60.0, 'Lockstep: wall time to wait for the nodes of wait_for; then '
                          'the plant names the missing ones and exits with status 1 [s]; '
                          '0 = wait forever', 0.0, 1e6, read_only=True),
    'start_delay': Spec(0.25, 'Lockstep: wall time between the graph being matched and step 0, '
                        'so that the remote side of discovery settles too [s]', 0.0, 60.0),
    'resend_period': Spec(0.5, 'Lockstep: wall time after which an unanswered step is '
                          'published again [s]', 0.01, 60.0),
    'bit_deadline': Spec(1, 'Realtime: a robot whose bit has not come within this many '
                         "periods of its step's poses holds mode 0 over the step (a robot's "
                         'watchdog) [periods]; 0 = keep the last bit', 0, 1000),
}

#: Pose intake (the controller, the recorder, the markers).
POSE_TIMEOUT = Spec(0.2, 'Wall time to wait for the rest of a pose set after its first '
                    'pose; then the controller sends mode 0 to the robots still missing and '
                    'the metrics cover the robots present [s]', 0.001, 60.0, read_only=True)
MAX_STAMP_JUMP = Spec(10.0, 'A pose or switching string stamped more than this after the '
                      'last decided step is rejected, so one bad clock cannot stall the '
                      'swarm [s]', 0.001, 1e6, read_only=True)

#: Message types a robot's pose may come in (the controller's and the recorder's pose_type).
POSE_TYPES = ('geometry_msgs/msg/PoseStamped', 'nav_msgs/msg/Odometry')

#: Pose subscription QoS: reliable (the graph's own, every pose) or sensor (best effort,
#: matching sensor-data publishers such as motion-capture drivers and odometry).
POSE_QOS_CHOICES = ('reliable', 'sensor')

POSE_TYPE = Spec(POSE_TYPES[0], 'Message type of the per-robot poses: PoseStamped (the '
                 'simulator, motion capture) or nav_msgs/msg/Odometry (odometry, '
                 'localisation filters; remap <prefix>_<i>/pose to them)',
                 choices=POSE_TYPES, read_only=True)
POSE_QOS = Spec('reliable', 'QoS of the pose subscriptions: reliable (every pose; lockstep '
                'needs it) or sensor (best effort, volatile, keep last 10: also matches '
                'best-effort sensor-data publishers)', choices=POSE_QOS_CHOICES,
                read_only=True)
DECIDE_ON = Spec('stamps', 'When to decide: stamps (on each set of poses that share one '
                 'stamp: the simulator, lockstep, motion capture stamping a frame) or clock '
                 "(every T, on each robot's latest pose: robots that stamp their own poses; "
                 'realtime only)', choices=('stamps', 'clock'), read_only=True)
MAX_POSE_AGE = Spec(0.2, 'decide_on clock: a robot whose latest pose is older than this at '
                    'the decision time is stale (mode 0, an obstacle) [s]', 0.001, 60.0,
                    read_only=True)
EXTRAPOLATE = Spec(True, 'decide_on clock: bring each pose to the decision time with the '
                   'model, in the bits already sent (swarm_core.clocked)', read_only=True)


def node_table(own: Mapping[str, Spec], shared: tuple[str, ...] | None = None,
               read_only: bool = False) -> dict[str, Spec]:
    """Return a node's full table: the shared robot parameters, then its `own`.

    Args:
        own: The node's own parameters.
        shared: The names of `ROBOT_SPECS` it takes (None: all).
        read_only: Make the robot model read-only (a plant: changing T or r mid-run
            would only half apply).

    """
    robot = {name: spec for name, spec in ROBOT_SPECS.items()
             if shared is None or name in shared}
    if read_only:
        robot = {name: dataclasses.replace(spec, read_only=True)
                 for name, spec in robot.items()}
    return {**robot, **own}


def plant_specs(own: Mapping[str, Spec], after: str = 'initial_poses') -> dict[str, Spec]:
    """Return a plant's full table: the robot model (read-only), `PLANT_SPECS`, `own`.

    Its own parameters come after `after` of the protocol's (e.g. the simulator's arena
    after its initial poses), so a table reads in the order of its section of the file.
    """
    protocol: dict[str, Spec] = {}
    for name, spec in PLANT_SPECS.items():
        protocol[name] = spec
        if name == after:
            protocol.update(own)
    protocol.update(own)
    return node_table(protocol, read_only=True)


def robot_params(values: Mapping[str, Any]) -> SwarmParams:
    """Build (and so validate) the robot model held in a node's parameter values.

    Raises:
        swarm_core.params.SwarmClfError: A value, or a combination, is not allowed.

    """
    return SwarmParams(**{f.name: values[f.name] for f in fields(SwarmParams)
                          if f.name in values})


def ros_arguments(values: Mapping[str, Any]) -> list[str]:
    """Return ``-p name:=value`` arguments (after ``--ros-args``) for one node's process.

    Values are written as JSON, which is YAML, so strings stay strings and floats stay
    floats (``-p run_name:="demo"``). A plain ``-p`` belongs to the parameter file's
    ``/**`` section, which swarm.yaml puts last so it wins over the node sections; unlike
    ``-p node:name:=value``, it also reaches a node in a namespace.
    """
    args: list[str] = []
    for name, value in values.items():
        args += ['-p', f'{name}:={json.dumps(value)}']
    return args


def parameter_file() -> Path:
    """Return the installed parameter file, share/swarm_ros/config/swarm.yaml."""
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory('swarm_ros')) / 'config' / 'swarm.yaml'

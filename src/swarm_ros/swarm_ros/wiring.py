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

"""The wiring of the swarm graph: every node's parameters, and which value goes where.

Each node's parameter table is written here once, as :class:`~swarm_ros.ros_params.Spec`
values (default, description with unit, range):

- `ROBOT_SPECS`, the parameters every swarm node shares: the robot model of Table 1
  (from the core's `swarm_core.params.PARAMETER_INFO`), ``num_robots`` and
  ``robot_prefix``. They are the ``/**`` section of ``config/swarm.yaml``;
- one table of its own per node (`SIMULATOR_SPECS`, `ROBOTARIUM_SPECS`,
  `CONTROLLER_SPECS`, `METRICS_SPECS`, `REPLAY_SPECS`), the node sections of that file.

The graph has one plant, the node that publishes the poses and applies the bits
(`PLANTS`): simulator_node (swarm_kinematic_sim) or robotarium_plant (swarm_robotarium,
the Robotarium's simulator rps); both speak the protocol of `swarm_ros.plant`.

`node_specs` gives a node its full table. `GraphConfig` describes one run of the whole
graph (swarm, strategy, seed, duration, bag) and `node_parameters` says which value each
node gets for it. make demo, the lockstep runner, the experiment runner and the tests all
start the graph through these two.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, fields
import json
from pathlib import Path
from typing import Any, Mapping

from rcl_interfaces.msg import ParameterType
from swarm_core.initial import ARENA_HEIGHT, ARENA_WIDTH
from swarm_core.laws import KERNELS
from swarm_core.links import LinkConfig
from swarm_core.params import PARAMETER_INFO, SwarmClfError, SwarmParams
from swarm_core.strategies import STRATEGIES
from swarm_ros.ros_params import Spec
from swarm_ros.topics import check_namespace, TRANSPORTS

__all__ = [
    'ADAPTER_SHARED', 'ADAPTER_SPECS', 'BARRIER_CERTIFICATES', 'CONTROLLER_SPECS',
    'GraphConfig', 'LOCKSTEP_POSE_TIMEOUT', 'MARKERS_SPECS', 'METRICS_SPECS',
    'MIN_SAFETY_RADIUS', 'NODES', 'PACKAGES', 'PLANTS', 'REPLAY_SPECS', 'ROBOTARIUM_SPECS',
    'ROBOT_SPECS', 'SIMULATOR_SPECS', 'TIMING_MODES', 'node_command', 'node_parameters',
    'node_specs', 'parameter_file', 'robot_params', 'ros_arguments', 'run_timeout',
    'WAIT_FOR',
]

#: Timing modes of the simulator.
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

SIMULATOR_SPECS = {
    'seed': Spec(1, 'Seed of the random initial poses', 0, 2**31 - 1, read_only=True),
    'initial_poses': Spec(
        (), 'Explicit initial poses [x0, y0, theta0, x1, ...] in m, m, rad (3 N values); '
        'empty: random poses from seed', read_only=True,
        array_type=ParameterType.PARAMETER_DOUBLE_ARRAY),
    'arena_width': Spec(ARENA_WIDTH, 'Width of the initial-position rectangle [m]', 0.0, 1e4,
                        read_only=True),
    'arena_height': Spec(ARENA_HEIGHT, 'Height of the initial-position rectangle [m]', 0.0,
                         1e4, read_only=True),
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

#: The plants of the graph (nodes that publish the poses and apply the bits).
PLANTS = ('simulator_node', 'robotarium_plant')

#: rps barrier certificates robotarium_plant can apply (swarm_robotarium.rps_plant's
#: BARRIERS; its tests check that the two agree).
BARRIER_CERTIFICATES = ('none', 'unicycle', 'unicycle_with_boundary')

#: The smallest safety radius rps's unicycle barrier certificates accept [m].
MIN_SAFETY_RADIUS = 0.12

#: robotarium_plant's own parameters; those of the protocol are the simulator's.
ROBOTARIUM_SPECS = {
    **{name: SIMULATOR_SPECS[name] for name in (
        'seed', 'initial_poses', 'timing_mode', 'duration', 'wait_for', 'start_timeout',
        'start_delay', 'resend_period', 'bit_deadline')},
    'arena_margin': Spec(ROBOT_SPECS['r'].default, 'Random initial poses keep their centres '
                         'this far from the edges of the Robotarium arena [m]', 0.0, 0.9,
                         read_only=True),
    'barrier_certificate': Spec('none', 'rps barrier certificate applied to the velocities: '
                                'none, unicycle, or unicycle_with_boundary (also keeps the '
                                'robots inside the arena)', choices=BARRIER_CERTIFICATES,
                                read_only=True),
    'safety_radius': Spec(MIN_SAFETY_RADIUS, 'Barrier certificate: distance the robots keep '
                          f'[m]; rps refuses less than {MIN_SAFETY_RADIUS} m',
                          MIN_SAFETY_RADIUS, 1.0, read_only=True),
}

_POSE_TIMEOUT = Spec(0.2, 'Wall time to wait for the rest of a pose set after its first '
                     'pose; then the controller sends mode 0 to the robots still missing and '
                     'the metrics cover the robots present [s]', 0.001, 60.0, read_only=True)
_MAX_STAMP_JUMP = Spec(10.0, 'A pose or switching string stamped more than this after the '
                       'last decided step is rejected, so one bad clock cannot stall the '
                       'swarm [s]', 0.001, 1e6, read_only=True)

#: Message types a robot's pose may come in (the controller's and the recorder's pose_type).
POSE_TYPES = ('geometry_msgs/msg/PoseStamped', 'nav_msgs/msg/Odometry')

#: Pose subscription QoS: reliable (the graph's own, every pose) or sensor (best effort,
#: matching sensor-data publishers such as motion-capture drivers and odometry).
POSE_QOS_CHOICES = ('reliable', 'sensor')

_POSE_TYPE = Spec(POSE_TYPES[0], 'Message type of the per-robot poses: PoseStamped (the '
                  'simulator, motion capture) or nav_msgs/msg/Odometry (odometry, '
                  'localisation filters; remap <prefix>_<i>/pose to them)',
                  choices=POSE_TYPES, read_only=True)
_POSE_QOS = Spec('reliable', 'QoS of the pose subscriptions: reliable (every pose; lockstep '
                 'needs it) or sensor (best effort, volatile, keep last 10: also matches '
                 'best-effort sensor-data publishers)', choices=POSE_QOS_CHOICES,
                 read_only=True)
_DECIDE_ON = Spec('stamps', 'When to decide: stamps (on each set of poses that share one '
                  'stamp: the simulator, lockstep, motion capture stamping a frame) or clock '
                  "(every T, on each robot's latest pose: robots that stamp their own poses; "
                  'realtime only)', choices=('stamps', 'clock'), read_only=True)
_MAX_POSE_AGE = Spec(0.2, 'decide_on clock: a robot whose latest pose is older than this at '
                     'the decision time is stale (mode 0, an obstacle) [s]', 0.001, 60.0,
                     read_only=True)
_EXTRAPOLATE = Spec(True, 'decide_on clock: bring each pose to the decision time with the '
                    'model, in the bits already sent (swarm_core.clocked)', read_only=True)

CONTROLLER_SPECS = {
    'strategy': Spec('clf_ca', 'Switching law: clf (eq. 8-13), clf_ca (collision avoidance, '
                     'eq. 17-23), clf_track (clf_ca plus target tracking, eq. 24), '
                     'clf_predictive (a descent on the exact next-sample V) or sa '
                     '(Gauci et al. baseline)', choices=STRATEGIES),
    'target_x': Spec(0.0, 'clf_track: x of the target point p_o [m]', -1e6, 1e6),
    'target_y': Spec(0.0, 'clf_track: y of the target point p_o [m]', -1e6, 1e6),
    'shield': Spec(True, 'clf_ca and clf_track: demote robots to mode 0 until no pair comes '
                   'closer than d_safe within the next period (swarm_core.shield); false: '
                   "the paper's exact law"),
    'pose_timeout': _POSE_TIMEOUT,
    'max_stamp_jump': _MAX_STAMP_JUMP,
    'wait_for': Spec((), 'Lockstep: the nodes (by name, in this namespace) that must read '
                     'the bits and the switching string before the first decision is sent '
                     '(the graph runners give the recorder, metrics_node); empty: send at '
                     'once', read_only=True,
                     array_type=ParameterType.PARAMETER_STRING_ARRAY),
    'stale_obstacle_timeout': Spec(
        5.0, 'A robot whose pose stops arriving stays an obstacle at its last pose, grown by '
        'how far it could have moved since, for this long; then it is dropped [s]',
        0.0, 3600.0),
    'stats_period': Spec(10.0, 'Wall period of the decision-time log line [s]', 0.1, 3600.0,
                         read_only=True),
    'bounds': Spec((), 'Collision shield: keep every robot inside [xmin, xmax, ymin, ymax] '
                   '(m), e.g. the Robotarium arena; empty: no rectangle',
                   array_type=ParameterType.PARAMETER_DOUBLE_ARRAY),
    'bounds_margin': Spec(0.0, 'Collision shield: distance kept from the bounds, e.g. the '
                          'robot radius r [m]', 0.0, 100.0),
    'pose_delay': Spec(0, 'Imperfect link: poses reach the law this many samples late',
                       0, 1000, read_only=True),
    'bit_delay': Spec(0, 'Imperfect link: bits reach the robots this many samples late',
                      0, 1000, read_only=True),
    'pose_loss': Spec(0.0, "Imperfect link: probability that a robot's pose of a sample is "
                      'lost (the law keeps its previous one)', 0.0, 0.999, read_only=True),
    'bit_loss': Spec(0.0, "Imperfect link: probability that a robot's bit of a sample is "
                     'lost (the robot keeps its previous one)', 0.0, 0.999, read_only=True),
    'pose_noise': Spec(0.0, 'Imperfect link: std of the noise on the measured x and y [m]',
                       0.0, 10.0, read_only=True),
    'heading_noise': Spec(0.0, 'Imperfect link: std of the noise on the measured heading '
                          '[rad]', 0.0, 10.0, read_only=True),
    'compensate': Spec(False, 'Predict the poses forward through the bits already sent, '
                       'against the delays (swarm_core.links.Compensator)', read_only=True),
    'link_seed': Spec(0, "Seed of the links' random losses and noise (lockstep runs are "
                      'deterministic from it)', 0, 2**31 - 1, read_only=True),
    'kernel': Spec('auto', 'How clf_ca and clf_track evaluate the law: auto (compiled with '
                   'numba from N = 64), numpy, numba (exact, the same bits) or tree '
                   '(O(N log N), approximate far field, for 10,000 robots)',
                   choices=KERNELS, read_only=True),
    'pose_type': _POSE_TYPE,
    'pose_qos': _POSE_QOS,
    'decide_on': _DECIDE_ON,
    'max_pose_age': _MAX_POSE_AGE,
    'extrapolate': _EXTRAPOLATE,
}

METRICS_SPECS = {
    'pose_timeout': _POSE_TIMEOUT,
    'max_stamp_jump': _MAX_STAMP_JUMP,
    'record': Spec(True, 'Record the run to a bag', read_only=True),
    'bag_dir': Spec('bags', 'Folder of the bags [path]', read_only=True),
    'run_name': Spec('', 'Name of the bag folder; empty: run_<date>_<time>', read_only=True),
    'exit_at_end': Spec(True, "Close the bag and exit once the plant's run is over: its last "
                        'step (swarm/simulator_info says which) recorded, or end_timeout '
                        'after it was due; false: record until stopped', read_only=True),
    'end_timeout': Spec(5.0, "Wall time to wait for the rest of the run's last step once it "
                        'is due, before closing the bag with what it has (named in its '
                        'metadata) [s]', 0.0, 3600.0, read_only=True),
    'pose_type': _POSE_TYPE,
    'pose_qos': _POSE_QOS,
    'decide_on': Spec('stamps', "As the controller's decide_on: stamps (measure each "
                      "decision on the poses of its stamp) or clock (on each robot's latest "
                      'pose, brought to the decision time as the controller does)',
                      choices=('stamps', 'clock'), read_only=True),
    'max_pose_age': _MAX_POSE_AGE,
    'extrapolate': _EXTRAPOLATE,
}

#: Largest replay speed factor.
MAX_REPLAY_RATE = 1000.0

REPLAY_SPECS = {
    'bag': Spec('', 'Bag to replay: a rosbag2 directory or an .mcap file [path]',
                read_only=True),
    'rate': Spec(1.0, 'Replay speed factor: 2.0 replays twice as fast', 0.001,
                 MAX_REPLAY_RATE, read_only=True),
    'loop': Spec(False, 'Replay the bag again and again (stamps are not rewritten)',
                 read_only=True),
    'topics': Spec((), 'Topics to replay (with topic_regex: their union); empty: all but '
                   '/swarm/run_info', read_only=True,
                   array_type=ParameterType.PARAMETER_STRING_ARRAY),
    'topic_regex': Spec('', 'Replay the topics this regular expression matches in full, '
                        'e.g. "/robot_[0-9]+/pose"; empty: none', read_only=True),
    'start_offset': Spec(0.0, 'Skip this much of the bag from its start [s]', 0.0, 1e9,
                         read_only=True),
    'wait_for_subscribers': Spec(0, 'Start once every publisher has at least this many '
                                 'subscribers [count]', 0, 10000, read_only=True),
    'wait_timeout': Spec(10.0, 'Start anyway after waiting this long for subscribers [s]',
                         0.0, 3600.0, read_only=True),
}

MARKERS_SPECS = {
    'rate': Spec(10.0, "Marker arrays per second of the poses' time (simulated time in "
                 'lockstep, wall time on live robots) [Hz]', 0.01, 1000.0, read_only=True),
    'frame_id': Spec('world', "Frame of the markers: the poses' frame, RViz's fixed frame",
                     read_only=True),
    'pose_timeout': _POSE_TIMEOUT,
    'max_stamp_jump': _MAX_STAMP_JUMP,
    'target_x': Spec(0.0, 'clf_track: x of the target shown, as the controller has it [m]',
                     -1e6, 1e6),
    'target_y': Spec(0.0, 'clf_track: y of the target shown, as the controller has it [m]',
                     -1e6, 1e6),
}

#: cmd_vel_adapter's own parameters (swarm_robots: bits to velocity commands).
ADAPTER_SPECS = {
    'message_type': Spec(
        'twist_stamped', 'Command type: twist_stamped (geometry_msgs/TwistStamped, what '
        "Jazzy's diff_drive_controller takes) or twist (geometry_msgs/Twist)",
        choices=('twist_stamped', 'twist'), read_only=True),
    'cmd_vel_topic': Spec(
        'cmd_vel', "Command topic under each robot's name, <prefix>_<i>/<cmd_vel_topic> "
        '(e.g. diff_drive_controller/cmd_vel)', read_only=True),
    'frame_id': Spec('base_link', 'frame_id of each TwistStamped', read_only=True),
    'publish_period': Spec(0.05, "Wall period at which every robot's command is sent again "
                           '[s]', 0.001, 10.0, read_only=True),
    'bit_timeout': Spec(0.5, 'A robot whose mode bit has not arrived for this long gets a '
                        'zero twist until the next bit (wall time) [s]', 0.001, 3600.0),
    'max_linear_speed': Spec(0.0, 'Platform limit on |v| [m/s]; 0 = none', 0.0, 100.0),
    'max_angular_speed': Spec(0.0, 'Platform limit on |omega| [rad/s]; 0 = none', 0.0,
                              1000.0),
    'limit_mode': Spec('scale', 'How the limits apply: scale (v and omega by one factor, '
                       "keeping the mode's turning radius) or clip (each on its own)",
                       choices=('scale', 'clip')),
    'robot_wheel_speeds': Spec(
        (), 'Per-robot wheel speeds [v_r0, v_l0, v_r1, v_l1] of robot 0, then robot 1, ... '
        '(4 N values) [m/s]; empty: v_r0, v_l0, v_r1, v_l1 for every robot',
        array_type=ParameterType.PARAMETER_DOUBLE_ARRAY),
}

#: The shared robot parameters the adapter takes: the wheel speeds of both modes, d_iw, N
#: and the topic prefix (so it reads the '/**' section of config/swarm.yaml).
ADAPTER_SHARED = ('d_iw', 'v_r0', 'v_l0', 'v_r1', 'v_l1', 'num_robots', 'robot_prefix')

_OWN_SPECS = {
    'simulator_node': SIMULATOR_SPECS,
    'robotarium_plant': ROBOTARIUM_SPECS,
    'controller_node': CONTROLLER_SPECS,
    'metrics_node': METRICS_SPECS,
    'markers_node': MARKERS_SPECS,
    'cmd_vel_adapter': ADAPTER_SPECS,
    'replay_node': REPLAY_SPECS,
}

#: The nodes of the graph, in start order (the listeners before the plant talks).
NODES = ('metrics_node', 'controller_node', 'markers_node', 'cmd_vel_adapter',
         'simulator_node', 'robotarium_plant', 'replay_node')

#: The package of each node's executable.
PACKAGES = {
    'simulator_node': 'swarm_kinematic_sim',
    'robotarium_plant': 'swarm_robotarium',
    'controller_node': 'swarm_clf_controller',
    'metrics_node': 'swarm_recorder',
    'markers_node': 'swarm_clf_controller',
    'cmd_vel_adapter': 'swarm_robots',
    'replay_node': 'swarm_recorder',
}


def node_specs(node: str) -> dict[str, Spec]:
    """Return every parameter `node` declares: the shared robot ones, then its own.

    The replay node takes no robot parameters. In a plant (`PLANTS`) the robot model is
    read-only (changing T or r mid-run would only half apply).

    Raises:
        KeyError: `node` is not one of `NODES`.

    """
    own = _OWN_SPECS[node]
    if node == 'replay_node':
        return dict(own)
    if node == 'cmd_vel_adapter':
        return {**{name: ROBOT_SPECS[name] for name in ADAPTER_SHARED}, **own}
    robot = ROBOT_SPECS
    if node in PLANTS:
        robot = {name: _read_only(spec) for name, spec in robot.items()}
    return {**robot, **own}


def _read_only(spec: Spec) -> Spec:
    return dataclasses.replace(spec, read_only=True)


def robot_params(values: Mapping[str, Any]) -> SwarmParams:
    """Build (and so validate) the robot model held in a node's parameter values.

    Raises:
        swarm_core.params.SwarmClfError: A value, or a combination, is not allowed.

    """
    return SwarmParams(**{f.name: values[f.name] for f in fields(SwarmParams)
                          if f.name in values})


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
        params: Robot model (default: Table 1).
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
        plant: The node that publishes the poses and applies the bits, one of `PLANTS`:
            simulator_node (its initial poses uniform in `arena`) or robotarium_plant
            (rps; initial poses uniform in the Robotarium arena, whose size `arena` must
            then be).
        barrier_certificate: robotarium_plant: rps's barrier certificate, one of
            `BARRIER_CERTIFICATES` ('none' with simulator_node).
        safety_radius: robotarium_plant: the certificate's safety radius [m].
        bounds: The controller's shield rectangle (xmin, xmax, ymin, ymax) [m], or None.
        bounds_margin: Distance the shield keeps the centres from `bounds` [m].
        links: The controller's imperfect links (`swarm_core.links.LinkConfig`: delay,
            loss and noise per direction, compensation, seed), or None: ideal.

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
    start_delay: float = SIMULATOR_SPECS['start_delay'].default
    namespace: str = '/'
    transport: str = 'per_robot'
    plant: str = 'simulator_node'
    barrier_certificate: str = 'none'
    safety_radius: float = MIN_SAFETY_RADIUS
    bounds: tuple[float, float, float, float] | None = None
    bounds_margin: float = 0.0
    links: LinkConfig | None = None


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
        SwarmClfError: An unknown plant, a barrier certificate for simulator_node, or an
            `arena` other than the Robotarium's for robotarium_plant.

    """
    robot = dict(config.params.to_dict(), num_robots=config.num_robots,
                 transport=config.transport)
    lockstep = config.timing_mode == 'lockstep'
    pose_timeout = LOCKSTEP_POSE_TIMEOUT if lockstep else _POSE_TIMEOUT.default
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
        link = config.links
        controller.update(pose_delay=link.pose_delay, bit_delay=link.bit_delay,
                          pose_loss=link.pose_loss, bit_loss=link.bit_loss,
                          pose_noise=link.pose_noise, heading_noise=link.heading_noise,
                          compensate=bool(link.compensate), link_seed=link.seed)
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
    if config.plant not in PLANTS:
        raise SwarmClfError('plant', config.plant, 'one of ' + ', '.join(PLANTS))
    plant = dict(robot, seed=config.seed, timing_mode=config.timing_mode,
                 duration=config.duration, start_delay=config.start_delay)
    if config.plant == 'simulator_node':
        if config.barrier_certificate != 'none':
            raise SwarmClfError('barrier_certificate', config.barrier_certificate,
                                "'none' with plant simulator_node (rps's barrier certificates "
                                'need plant robotarium_plant)')
        plant.update(arena_width=config.arena[0], arena_height=config.arena[1])
    else:
        if tuple(config.arena) != (ARENA_WIDTH, ARENA_HEIGHT):
            raise SwarmClfError('arena', tuple(config.arena),
                                f'({ARENA_WIDTH}, {ARENA_HEIGHT}) with plant robotarium_plant '
                                '(its initial poses are uniform in the Robotarium arena)')
        plant.update(barrier_certificate=config.barrier_certificate,
                     safety_radius=config.safety_radius)
    if config.initial_poses is not None:
        plant['initial_poses'] = list(config.initial_poses)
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


def node_command(node: str, values: Mapping[str, Any] | None = None,
                 namespace: str = '/') -> list[str]:
    """Return the command line that starts `node` as ``ros2 run`` would.

    The installed executable, the namespace (``-r __ns:=`` unless '/'), the parameter
    file, then ``-p`` for each of `values` (which take precedence over the file).
    """
    from ament_index_python.packages import get_package_prefix
    package = PACKAGES[node]
    exe = Path(get_package_prefix(package)) / 'lib' / package / node
    ns = [] if check_namespace(namespace) == '/' else ['-r', f'__ns:={namespace}']
    return [str(exe), '--ros-args', *ns, '--params-file', str(parameter_file()),
            *ros_arguments(values or {})]

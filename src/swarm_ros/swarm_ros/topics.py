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

"""Topic names of the swarm graph: the public interface, written down once.

Pure module (no rclpy): the nodes, the recorder, the replayer and the offline analysis
all take their names from here.

Every name is relative, as ROS names go, so ``--ros-args -r __ns:=/lab1`` moves a whole
graph under /lab1 and remapping works as usual; without a namespace they resolve to:

- ``/<prefix>_<i>/pose``  geometry_msgs/msg/PoseStamped, robot i's pose (simulator)
- ``/<prefix>_<i>/mode``  std_msgs/msg/Bool, robot i's one-bit command, true = mode 1
- ``/swarm/switching_string``  swarm_interfaces/msg/SwitchingString (controller)
- ``/swarm/metrics``  swarm_interfaces/msg/SwarmMetrics (metrics node)
- ``/swarm/simulator_info``  std_msgs/msg/String, latched JSON: run id, seed, initial
  poses, parameters and timing of the simulation (simulator), so a recorder can store them
- ``/swarm/poses``  geometry_msgs/msg/PoseArray, every robot's pose in robot order
  (transport batched or both; `swarm_ros.batched`)
- ``/swarm/modes``  swarm_interfaces/msg/ModeFrame, every robot's bit packed in
  ceil(N / 8) bytes (transport batched or both)
- ``/swarm/markers``  visualization_msgs/msg/MarkerArray, the swarm for RViz and Foxglove
  (markers node)

``/clock`` (rosgraph_msgs/msg/Clock, simulated time in lockstep) stays absolute: it is
where every ROS node with use_sim_time reads its time. Graphs that share a domain in
lockstep remap it (``-r /clock:=/lab1/clock``) if anything reads it.

A bag holds fully qualified names (``/lab1/robot_0/pose``), as rosbag2 records them;
`qualify` gives them for a namespace.
"""

from __future__ import annotations

import re

from swarm_core.params import SwarmClfError

DEFAULT_PREFIX = 'robot'
SWITCHING_STRING_TOPIC = 'swarm/switching_string'
METRICS_TOPIC = 'swarm/metrics'
CLOCK_TOPIC = '/clock'
SIMULATOR_INFO_TOPIC = 'swarm/simulator_info'
POSES_TOPIC = 'swarm/poses'
MODES_TOPIC = 'swarm/modes'
MARKERS_TOPIC = 'swarm/markers'

POSE_TYPE = 'geometry_msgs/msg/PoseStamped'
MODE_TYPE = 'std_msgs/msg/Bool'
SWITCHING_STRING_TYPE = 'swarm_interfaces/msg/SwitchingString'
METRICS_TYPE = 'swarm_interfaces/msg/SwarmMetrics'
CLOCK_TYPE = 'rosgraph_msgs/msg/Clock'
SIMULATOR_INFO_TYPE = 'std_msgs/msg/String'
POSES_TYPE = 'geometry_msgs/msg/PoseArray'
MODES_TYPE = 'swarm_interfaces/msg/ModeFrame'
MARKERS_TYPE = 'visualization_msgs/msg/MarkerArray'

#: How poses and bits travel: a topic per robot and direction (the default, for small N
#: and real robots), one frame per step (/swarm/poses and /swarm/modes), or both.
TRANSPORTS = ('per_robot', 'batched', 'both')


def per_robot(transport: str) -> bool:
    """Return whether `transport` uses the per-robot pose and mode topics."""
    return transport in ('per_robot', 'both')


def batched(transport: str) -> bool:
    """Return whether `transport` uses the /swarm/poses and /swarm/modes frames."""
    return transport in ('batched', 'both')


_PREFIX_RE = re.compile(r'^[A-Za-z][A-Za-z0-9_]*$')


def check_prefix(prefix: str) -> str:
    """Return `prefix` if it is a valid robot namespace prefix, else raise ValueError."""
    if not isinstance(prefix, str) or not _PREFIX_RE.match(prefix) or '__' in prefix:
        raise ValueError(
            f'robot_prefix={prefix!r} is not a valid namespace prefix: use a letter then '
            'letters, digits or single underscores (e.g. "robot")')
    return prefix


def pose_topic(index: int, prefix: str = DEFAULT_PREFIX) -> str:
    """Return the (relative) pose topic of robot `index`, e.g. ``robot_3/pose``."""
    return f'{prefix}_{int(index)}/pose'


def mode_topic(index: int, prefix: str = DEFAULT_PREFIX) -> str:
    """Return the (relative) mode-bit topic of robot `index`, e.g. ``robot_3/mode``."""
    return f'{prefix}_{int(index)}/mode'


def robot_index(topic: str, prefix: str = DEFAULT_PREFIX, namespace: str = '/') -> int | None:
    """Return i for robot i's pose or mode topic, relative or qualified in `namespace`."""
    base = namespace.rstrip('/')
    match = re.fullmatch(rf'(?:{re.escape(base)}/)?{re.escape(prefix)}_(\d+)/(pose|mode)',
                         topic)
    return int(match.group(1)) if match else None


def check_namespace(namespace: str) -> str:
    """Return `namespace` ('/' or '/a/b') if it is a valid ROS namespace, else raise ValueError."""
    if not isinstance(namespace, str) or not re.fullmatch(
            r'/|(/[A-Za-z][A-Za-z0-9_]*)+', namespace) or '__' in namespace:
        raise ValueError(f'namespace={namespace!r} is not a ROS namespace: use "/" or '
                         '"/name[/name...]", each name a letter then letters, digits or _')
    return namespace


#: Longest run name: the recorder adds ``_<k>`` to a taken name and ``.mcap`` to the file,
#: and a file name has at most 255 bytes (NAME_MAX).
MAX_RUN_NAME = 200

_RUN_NAME_RE = re.compile(r'[A-Za-z0-9_][A-Za-z0-9_.-]*')


def check_run_name(name: str) -> str:
    """Return `name` if it is a plain run name (one folder inside bag_dir), else raise.

    A run name is one path component: no '/', so neither '../x' nor an absolute path
    leaves bag_dir; not '.' or '..', no NUL, no leading '-' (an option to a tool) or '.'
    (a hidden folder). Letters, digits, '_', '.' and '-' only, at most `MAX_RUN_NAME`.

    >>> check_run_name('clf_ca_n6_seed1')
    'clf_ca_n6_seed1'

    Raises:
        SwarmClfError: Naming run_name, the value and the rule.

    """
    if not (isinstance(name, str) and len(name) <= MAX_RUN_NAME
            and _RUN_NAME_RE.fullmatch(name)):
        raise SwarmClfError(
            f'invalid run_name={name!r}: a run name is one plain folder name inside '
            f'bag_dir: 1 to {MAX_RUN_NAME} letters, digits, "_", "." or "-", not starting '
            'with "." or "-" (no "/", no "..")')
    return name


def qualify(name: str, namespace: str = '/') -> str:
    """Return the fully qualified name of `name` in `namespace` (no remapping).

    >>> qualify('swarm/metrics', '/lab1')
    '/lab1/swarm/metrics'
    >>> qualify('/clock', '/lab1')
    '/clock'
    """
    if name.startswith('/'):
        return name
    return f'{check_namespace(namespace).rstrip("/")}/{name}'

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

- ``/<prefix>_<i>/pose``  geometry_msgs/msg/PoseStamped, robot i's pose (simulator)
- ``/<prefix>_<i>/mode``  std_msgs/msg/Bool, robot i's one-bit command, true = mode 1
- ``/swarm/switching_string``  swarm_interfaces/msg/SwitchingString (controller)
- ``/swarm/metrics``  swarm_interfaces/msg/SwarmMetrics (metrics node)
- ``/clock``  rosgraph_msgs/msg/Clock, simulated time in lockstep (simulator)
- ``/swarm/simulator_info``  std_msgs/msg/String, latched JSON: seed, initial poses,
  parameters and timing of the simulation (simulator), so a recorder can store them
"""

from __future__ import annotations

import re

DEFAULT_PREFIX = 'robot'
SWITCHING_STRING_TOPIC = '/swarm/switching_string'
METRICS_TOPIC = '/swarm/metrics'
CLOCK_TOPIC = '/clock'
SIMULATOR_INFO_TOPIC = '/swarm/simulator_info'

POSE_TYPE = 'geometry_msgs/msg/PoseStamped'
MODE_TYPE = 'std_msgs/msg/Bool'
SWITCHING_STRING_TYPE = 'swarm_interfaces/msg/SwitchingString'
METRICS_TYPE = 'swarm_interfaces/msg/SwarmMetrics'
CLOCK_TYPE = 'rosgraph_msgs/msg/Clock'
SIMULATOR_INFO_TYPE = 'std_msgs/msg/String'

_PREFIX_RE = re.compile(r'^[A-Za-z][A-Za-z0-9_]*$')


def check_prefix(prefix: str) -> str:
    """Return `prefix` if it is a valid robot namespace prefix, else raise ValueError."""
    if not isinstance(prefix, str) or not _PREFIX_RE.match(prefix) or '__' in prefix:
        raise ValueError(
            f'robot_prefix={prefix!r} is not a valid namespace prefix: use a letter then '
            'letters, digits or single underscores (e.g. "robot")')
    return prefix


def pose_topic(index: int, prefix: str = DEFAULT_PREFIX) -> str:
    """Return the pose topic of robot `index`, e.g. ``/robot_3/pose``."""
    return f'/{prefix}_{int(index)}/pose'


def mode_topic(index: int, prefix: str = DEFAULT_PREFIX) -> str:
    """Return the mode-bit topic of robot `index`, e.g. ``/robot_3/mode``."""
    return f'/{prefix}_{int(index)}/mode'


def robot_index(topic: str, prefix: str = DEFAULT_PREFIX) -> int | None:
    """Return i for ``/<prefix>_<i>/pose`` or ``/<prefix>_<i>/mode``, else None."""
    match = re.fullmatch(rf'/{re.escape(prefix)}_(\d+)/(pose|mode)', topic)
    return int(match.group(1)) if match else None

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

"""cmd_vel_adapter's parameter table (`ADAPTER_SPECS`) and the shared ones it takes."""

from __future__ import annotations

from rcl_interfaces.msg import ParameterType
from swarm_ros.ros_params import Spec
from swarm_ros.wiring import node_table

__all__ = ['ADAPTER_SHARED', 'ADAPTER_SPECS', 'node_specs']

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


_OWN = {'cmd_vel_adapter': ADAPTER_SPECS}


def node_specs(node: str) -> dict[str, Spec]:
    """Return every parameter `node` of swarm_robots declares: the shared ones, then its own.

    Raises:
        KeyError: `node` is not a node of swarm_robots.

    """
    return node_table(_OWN[node], ADAPTER_SHARED)

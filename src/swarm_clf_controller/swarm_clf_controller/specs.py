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

"""The parameter tables of controller_node (`CONTROLLER_SPECS`) and markers_node.

`node_specs` adds the robot model every swarm node shares (`swarm_ros.wiring.ROBOT_SPECS`).
"""

from __future__ import annotations

from rcl_interfaces.msg import ParameterType
from swarm_core.laws import KERNELS
from swarm_core.links import LINK_INFO, LinkConfig
from swarm_core.strategies import parameter_description, REGISTRY, STRATEGIES
from swarm_ros.ros_params import Spec
from swarm_ros.wiring import (
    DECIDE_ON, EXTRAPOLATE, MAX_POSE_AGE, MAX_STAMP_JUMP, node_table, POSE_QOS, POSE_TIMEOUT,
    POSE_TYPE)

__all__ = ['CONTROLLER_SPECS', 'MARKERS_SPECS', 'node_specs']


def _link_specs() -> dict[str, Spec]:
    """Return the imperfect links' parameters, read-only, from `LinkConfig`'s fields."""
    defaults = LinkConfig()
    return {info.parameter: Spec(getattr(defaults, name), info.description, info.low,
                                 info.high, read_only=True)
            for name, info in LINK_INFO.items()}


CONTROLLER_SPECS = {
    'strategy': Spec('clf_ca', parameter_description(), choices=STRATEGIES),
    'target_x': Spec(0.0, 'clf_track: x of the target point p_o [m]', -1e6, 1e6),
    'target_y': Spec(0.0, 'clf_track: y of the target point p_o [m]', -1e6, 1e6),
    'shield': Spec(True, ', '.join(s.name for s in REGISTRY.values() if s.shielded)
                   + ': demote robots to mode 0 until no pair comes closer than d_safe '
                   "within the next period (swarm_core.shield); false: the paper's exact law"),
    'pose_timeout': POSE_TIMEOUT,
    'max_stamp_jump': MAX_STAMP_JUMP,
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
    'shield_margin': Spec(0.0, "Collision shield: robust margin, a bound on each robot's "
                          'pose error per period (pairs keep d_safe + 2 shield_margin apart, '
                          "centres shield_margin further inside the bounds), e.g. a plant's "
                          'declared_pose_error in simulator_info; 0: the exact shield [m]',
                          0.0, 1.0),
    'plant_latency': Spec(0, "The plant's poses are this many periods late (e.g. "
                          "mujoco_plant's pose_latency): decide on them brought forward "
                          'through the bits already sent (swarm_core.latency); compensates a '
                          "real delay, unlike the links' pose_delay, which simulates one "
                          '(decide_on stamps) [periods]', 0, 1000, read_only=True),
    **_link_specs(),
    'kernel': Spec('auto', 'How clf_ca and clf_track evaluate the law: auto (compiled with '
                   'numba from N = 64), numpy, numba (exact, the same bits) or tree '
                   '(O(N log N), approximate far field, for 10,000 robots)',
                   choices=KERNELS, read_only=True),
    'pose_type': POSE_TYPE,
    'pose_qos': POSE_QOS,
    'decide_on': DECIDE_ON,
    'max_pose_age': MAX_POSE_AGE,
    'extrapolate': EXTRAPOLATE,
}

MARKERS_SPECS = {
    'rate': Spec(10.0, "Marker arrays per second of the poses' time (simulated time in "
                 'lockstep, wall time on live robots) [Hz]', 0.01, 1000.0, read_only=True),
    'frame_id': Spec('world', "Frame of the markers: the poses' frame, RViz's fixed frame",
                     read_only=True),
    'pose_timeout': POSE_TIMEOUT,
    'max_stamp_jump': MAX_STAMP_JUMP,
    'target_x': Spec(0.0, 'clf_track: x of the target shown, as the controller has it [m]',
                     -1e6, 1e6),
    'target_y': Spec(0.0, 'clf_track: y of the target shown, as the controller has it [m]',
                     -1e6, 1e6),
}


_OWN = {'controller_node': CONTROLLER_SPECS, 'markers_node': MARKERS_SPECS}


def node_specs(node: str) -> dict[str, Spec]:
    """Return every parameter `node` of swarm_clf_controller declares (shared, then own).

    Raises:
        KeyError: `node` is not a node of swarm_clf_controller.

    """
    return node_table(_OWN[node])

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

"""Parameters of the nodes that evaluate a control law: the controller and the metrics."""

from __future__ import annotations

from typing import Any

import numpy as np
from swarm_clf_controller.strategies import STRATEGIES
from swarm_kinematic_sim.params import SwarmParams, validate_target
from swarm_kinematic_sim.ros_params import Spec, swarm_params_from

CONTROL_SPECS = {
    'strategy': Spec('clf_ca', 'Switching law: clf (eq. 8-13), clf_ca (collision avoidance, '
                     'eq. 17-23), clf_track (clf_ca plus target tracking, eq. 24) or sa '
                     '(Gauci et al. baseline)', choices=STRATEGIES),
    'target_x': Spec(0.0, 'clf_track: x of the target point p_o [m]', -1e6, 1e6),
    'target_y': Spec(0.0, 'clf_track: y of the target point p_o [m]', -1e6, 1e6),
    'pose_timeout': Spec(0.2, 'Wall time to wait for the rest of a pose set after its first '
                         'pose; then the controller sends mode 0 to the robots still '
                         'missing and the metrics cover the robots present [s]', 0.001, 60.0,
                         read_only=True),
    'max_stamp_jump': Spec(10.0, 'A pose or switching string stamped more than this after '
                           'the last decided step is rejected, so one bad clock cannot '
                           'stall the swarm [s]', 0.001, 1e6, read_only=True),
}


def control_config(values: dict[str, Any]) -> tuple[SwarmParams, str, np.ndarray | None]:
    """Validate a full set of values; return (parameters, strategy, target or None).

    Raises:
        SwarmClfError: a value, or a combination of values, is not allowed.

    """
    target = None
    if values['strategy'] == 'clf_track':
        target = validate_target((values['target_x'], values['target_y']))
    return swarm_params_from(values), values['strategy'], target

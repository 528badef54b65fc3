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

"""The controller's strategies by name, and one entry point `decide` for all of them.

- 'clf': plain aggregation CLF, eq. 8-13 (with a target: eq. 14-16);
- 'clf_ca': collision-avoidance CLF, eq. 17-23 (with a target: eq. 24);
- 'clf_track': collision-avoidance CLF plus tracking of a target, eq. 24 (target needed);
- 'sa': the self-organised aggregation baseline (Gauci et al. 2014), see `sa`.
"""

from __future__ import annotations

import numpy as np
from swarm_core.laws import collision_avoidance_law, LawResult, plain_law
from swarm_core.params import SwarmClfError, SwarmParams, validate_poses
from swarm_core.sa import sa_modes

__all__ = ['STRATEGIES', 'STRATEGY_DESCRIPTIONS', 'decide', 'validate_strategy']

#: Strategy names accepted by `decide` (and by the controller node's parameter).
STRATEGIES = ('clf', 'clf_ca', 'clf_track', 'sa')

#: name -> one-line description, e.g. for a ROS ParameterDescriptor.
STRATEGY_DESCRIPTIONS = {
    'clf': 'plain aggregation CLF (eq. 8-13; eq. 14-16 with a target)',
    'clf_ca': 'collision-avoidance CLF (eq. 17-23; eq. 24 with a target)',
    'clf_track': 'collision-avoidance CLF tracking a target point (eq. 24)',
    'sa': 'self-organised aggregation baseline, binary forward line-of-sight sensor',
}


def validate_strategy(strategy: object) -> str:
    """Return the strategy name or raise SwarmClfError.

    Args:
        strategy: Candidate name.

    Returns:
        The name, one of STRATEGIES.

    Raises:
        SwarmClfError: When it is not one of STRATEGIES.

    """
    if not isinstance(strategy, str) or strategy not in STRATEGIES:
        raise SwarmClfError('strategy', strategy, 'one of ' + ', '.join(STRATEGIES))
    return strategy


def decide(strategy: str, poses: np.ndarray, params: SwarmParams,
           target: np.ndarray | None = None) -> LawResult:
    """Switching string of a strategy at the given poses.

    Args:
        strategy: One of STRATEGIES.
        poses: (N, 3) or (B, N, 3) poses [x, y, theta], m and rad.
        params: Robot parameters.
        target: Target p_o (2,) or (B, 2), m: optional for 'clf' and 'clf_ca', required
            for 'clf_track', ignored by 'sa'.

    Returns:
        LawResult; for 'sa', g, v and v_dot are NaN (no Lyapunov function).

    Raises:
        SwarmClfError: For an unknown strategy, a missing target or invalid inputs.

    """
    strategy = validate_strategy(strategy)
    if strategy == 'clf':
        return plain_law(poses, params, target)
    if strategy == 'clf_ca':
        return collision_avoidance_law(poses, params, target)
    if strategy == 'clf_track':
        if target is None:
            raise SwarmClfError('target', None, "a point [x, y] (m) for strategy 'clf_track'")
        return collision_avoidance_law(poses, params, target)
    poses = validate_poses(poses)
    sigma = sa_modes(poses, params)
    nan = np.full(sigma.shape, np.nan)
    if sigma.ndim == 1:
        return LawResult(nan, sigma, float('nan'), float('nan'))
    return LawResult(nan, sigma, np.full(sigma.shape[:-1], np.nan),
                     np.full(sigma.shape[:-1], np.nan))

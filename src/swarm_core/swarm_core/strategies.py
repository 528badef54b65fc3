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

clf_ca and clf_track pass their string through the collision shield (`shield`) unless
`decide(..., shield=False)` asks for the paper's exact law; sa always stops robots
whose bodies would overlap within the period (the shield at 2 r).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from swarm_core.laws import collision_avoidance_law, finish, KERNELS, LawResult, plain_law
from swarm_core.params import SwarmClfError, SwarmParams, validate_poses
from swarm_core.predictive import predictive_law
from swarm_core.sa import sa_shielded
from swarm_core.shield import Bounds, shield as apply_shield

__all__ = ['SHIELDED', 'STRATEGIES', 'STRATEGY_DESCRIPTIONS', 'decide', 'validate_strategy']

#: Strategy names accepted by `decide` (and by the controller node's parameter).
STRATEGIES = ('clf', 'clf_ca', 'clf_track', 'clf_predictive', 'sa')

#: Strategies whose string goes through the collision shield unless told otherwise.
SHIELDED = ('clf_ca', 'clf_track', 'clf_predictive')

#: name -> one-line description, e.g. for a ROS ParameterDescriptor.
STRATEGY_DESCRIPTIONS = {
    'clf': 'plain aggregation CLF (eq. 8-13; eq. 14-16 with a target)',
    'clf_ca': 'collision-avoidance CLF (eq. 17-23; eq. 24 with a target)',
    'clf_track': 'collision-avoidance CLF tracking a target point (eq. 24)',
    'clf_predictive': 'predictive collision-avoidance CLF: descent on the exact next-sample '
                      'V over single-robot flips (eq. 17-23; eq. 24 with a target)',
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
           target: np.ndarray | None = None, *, shield: bool | None = None,
           obstacles: np.ndarray | None = None,
           margins: np.ndarray | None = None,
           bounds: Bounds | Sequence[float] | None = None,
           kernel: str = 'auto') -> LawResult:
    """Switching string of a strategy at the given poses.

    Args:
        strategy: One of STRATEGIES.
        poses: (N, 3) or (B, N, 3) poses [x, y, theta], m and rad.
        params: Robot parameters.
        target: Target p_o (2,) or (B, 2), m: optional for 'clf' and 'clf_ca', required
            for 'clf_track', ignored by 'sa'.
        shield: Apply the collision shield (`swarm_core.shield`, safety distance
            params.d_safe) to the law's string; None: on for SHIELDED strategies. 'sa'
            always has its own (bodies, 2 r).
        obstacles: (M, 2) still points the shield keeps robots d_safe + margin from
            (single run; e.g. robots whose poses stopped arriving).
        margins: (M,) extra distance from each obstacle, m.
        bounds: A rectangle the shield keeps every centre in (`swarm_core.shield.Bounds`,
            or xmin, xmax, ymin, ymax[, margin] in m); only with the shield of a SHIELDED
            strategy.
        kernel: How clf_ca, clf_track and clf_predictive evaluate their law
            (`swarm_core.laws.KERNELS`): 'auto' (compiled from N = AUTO_MIN_N when numba
            is there), 'numpy', 'numba' (exact, the same strings), or 'tree' (O(N log N),
            approximate far field; clf_ca and clf_track).

    Returns:
        LawResult; sigma is the shielded string, v_dot = sum sigma_i g_i of it, and
        demoted marks the robots the shield turned to mode 0. For 'sa', g, v and v_dot
        are NaN (no Lyapunov function).

    Raises:
        SwarmClfError: For an unknown strategy, a missing target, bounds without the
            shield, or invalid inputs.

    """
    strategy = validate_strategy(strategy)
    if not isinstance(kernel, str) or kernel not in KERNELS:
        raise SwarmClfError('kernel', kernel, 'one of ' + ', '.join(KERNELS))
    if bounds is not None and (strategy not in SHIELDED or shield is False):
        raise SwarmClfError('bounds', bounds, 'only with the shield of ' + ', '.join(
            repr(name) for name in SHIELDED) + ' (shield not False)')
    if strategy == 'sa':
        safe = sa_shielded(poses, params, obstacles=obstacles, margins=margins)
        batch = safe.sigma.shape[:-1]
        return finish(np.full(safe.sigma.shape, np.nan),
                      np.full(batch, np.nan) if batch else float('nan'),
                      safe.sigma, safe.demoted)
    if strategy == 'clf':
        law = plain_law(poses, params, target)
    elif strategy == 'clf_predictive':
        law = predictive_law(poses, params, target, kernel=kernel)
    else:
        if strategy == 'clf_track' and target is None:
            raise SwarmClfError('target', None, "a point [x, y] (m) for strategy 'clf_track'")
        law = collision_avoidance_law(poses, params, target, kernel=kernel)
    if shield is None:
        shield = strategy in SHIELDED
    if not shield:
        return law
    safe = apply_shield(validate_poses(poses), law.sigma, params, priority=law.g,
                        obstacles=obstacles, margins=margins, bounds=bounds)
    return finish(law.g, law.v, safe.sigma, safe.demoted)

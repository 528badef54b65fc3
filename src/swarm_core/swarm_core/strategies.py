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

"""The strategy registry: one record per switching strategy, and `decide` for all of them.

Each strategy is one `Strategy` record, registered once (`register`): its law, whether the
collision shield (`swarm_core.shield`) applies to it, whether it needs a target, whether it
has a Lyapunov function V, and a one-line description. Everything that lists or tells
strategies apart derives from the registry: `decide`, `STRATEGIES`, the controller's
``strategy`` parameter, the launch files' choices (checked in a test), the README's table
(`markdown_table`). Adding a strategy = its module (the law) plus one `register` call below.

The built-in strategies:

- 'clf': plain aggregation CLF, eq. 8-13 (with a target: eq. 14-16);
- 'clf_ca': collision-avoidance CLF, eq. 17-23 (with a target: eq. 24);
- 'clf_track': collision-avoidance CLF plus tracking of a target, eq. 24 (target needed);
- 'clf_predictive': descent on the exact next-sample V of clf_ca (`predictive`);
- 'sa': the self-organised aggregation baseline (Gauci et al. 2014), see `sa`.

The shielded ones (clf_ca, clf_track, clf_predictive) pass their string through the
collision shield unless `decide(..., shield=False)` asks for the paper's exact law (the
rule: `shield_applies`); sa always stops robots whose bodies would overlap within the
period (its own stop, the shield at 2 r).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
import re
from types import MappingProxyType
from typing import overload, Protocol

import numpy as np
from swarm_core.laws import collision_avoidance_law, finish, KERNELS, LawResult, plain_law
from swarm_core.params import SwarmClfError, SwarmParams, validate_poses
from swarm_core.predictive import predictive_law
from swarm_core.sa import sa_shielded
from swarm_core.shield import Bounds, shield as apply_shield, validate_margin

__all__ = ['REGISTRY', 'STRATEGIES', 'Strategy', 'StrategyLaw', 'decide', 'get_strategy',
           'markdown_table', 'needs_target', 'register', 'shield_applies', 'unregister',
           'validate_strategy']

#: What a strategy's name may be: a launch choice, a ROS string and a sweep cell
#: (``<name>+comp``) must all read it as it is.
NAME_PATTERN = re.compile(r'[a-z][a-z0-9_]*')


class StrategyLaw(Protocol):
    """The law of a strategy: its switching string (before the collision shield).

    It is called with the poses ((N, 3) or (B, N, 3)), the robot model, the target (None
    unless given; never None for a strategy that needs one) and, by keyword, the kernel
    (`swarm_core.laws.KERNELS`, a law may ignore it) and the still obstacles with their
    margins (None, or (M, 2) and (M,)): a shielded strategy's shield keeps robots from
    them, an unshielded law may use them for a stop of its own. It returns a LawResult;
    a strategy without V returns NaN g, v and v_dot.
    """

    def __call__(self, poses: np.ndarray, params: SwarmParams, target: np.ndarray | None,
                 *, kernel: str, obstacles: np.ndarray | None,
                 margins: np.ndarray | None) -> LawResult:
        """Return the law's LawResult at these poses."""
        ...  # pragma: no cover


@dataclass(frozen=True)
class Strategy:
    """One registered strategy.

    Attributes:
        name: Its name (`NAME_PATTERN`): the controller's ``strategy`` parameter value.
        law: Its law (`StrategyLaw`).
        shielded: Whether `decide` passes its string through the collision shield
            (unless ``shield=False``).
        needs_target: Whether it needs a target point (the controller's target_x,
            target_y): `decide` refuses it without one, the controller passes the target
            only to these, and markers and animations draw the target only for these.
        has_v: Whether it has a Lyapunov function V (else g, V and V-dot are NaN).
        description: One line for parameter descriptions, --help and the README table.
        guard: For an unshielded strategy whose law keeps robots apart on its own, how
            (the controller's warning when a pair starts below d_min); '' if it does not.

    """

    name: str
    law: StrategyLaw
    shielded: bool
    needs_target: bool
    has_v: bool
    description: str
    guard: str = ''


_REGISTRY: dict[str, Strategy] = {}

#: name -> Strategy of every registered strategy, in registration order (read-only, live).
REGISTRY: Mapping[str, Strategy] = MappingProxyType(_REGISTRY)


class _Names(Sequence[str]):
    """The registered names in registration order: a read-only view of the registry."""

    @overload
    def __getitem__(self, index: int) -> str: ...

    @overload
    def __getitem__(self, index: slice) -> Sequence[str]: ...

    def __getitem__(self, index: int | slice) -> str | Sequence[str]:
        return tuple(_REGISTRY)[index]

    def __len__(self) -> int:
        return len(_REGISTRY)

    def __iter__(self) -> Iterator[str]:
        return iter(tuple(_REGISTRY))

    def __contains__(self, name: object) -> bool:
        return name in _REGISTRY

    def __eq__(self, other: object) -> bool:
        return tuple(self) == (tuple(other) if isinstance(other, _Names) else other)

    def __hash__(self) -> int:
        return hash(tuple(self))

    def __repr__(self) -> str:
        return repr(tuple(self))


#: Names accepted by `decide` (and by the controller node's parameter): a live view of
#: the registry, so a strategy registered later is in it.
STRATEGIES: Sequence[str] = _Names()


def register(strategy: Strategy) -> Strategy:
    """Register a strategy; return it.

    Raises:
        SwarmClfError: When it is not a Strategy, its name is not a valid name
            (`NAME_PATTERN`) or already registered, or its law is not callable.

    """
    if not isinstance(strategy, Strategy):
        raise SwarmClfError('strategy', strategy, 'a swarm_core.strategies.Strategy')
    name = strategy.name
    if not isinstance(name, str) or NAME_PATTERN.fullmatch(name) is None:
        raise SwarmClfError('strategy name', name, 'lower case letters, digits and _, '
                            'starting with a letter')
    if name in _REGISTRY:
        raise SwarmClfError('strategy name', name, 'a name not registered yet')
    if not callable(strategy.law):
        raise SwarmClfError('law', strategy.law, 'a callable (swarm_core.strategies.'
                            'StrategyLaw)')
    _REGISTRY[name] = strategy
    return strategy


def unregister(name: str) -> Strategy:
    """Remove a registered strategy (e.g. a test's throwaway); return its record.

    Raises:
        SwarmClfError: When no strategy of that name is registered.

    """
    return _REGISTRY.pop(validate_strategy(name))


def validate_strategy(strategy: object) -> str:
    """Return the strategy name or raise SwarmClfError.

    Args:
        strategy: Candidate name.

    Returns:
        The name, one of STRATEGIES.

    Raises:
        SwarmClfError: When it is not one of STRATEGIES.

    """
    if not isinstance(strategy, str) or strategy not in _REGISTRY:
        raise SwarmClfError('strategy', strategy, 'one of ' + ', '.join(_REGISTRY))
    return strategy


def get_strategy(name: object) -> Strategy:
    """Return the record of a registered strategy (SwarmClfError for another name)."""
    return _REGISTRY[validate_strategy(name)]


def needs_target(name: object) -> bool:
    """Return whether `name` is a registered strategy that needs a target.

    Any other value (a recorded name of an unknown strategy, '') is False: for readers
    of decisions and bags, which show the target only where it is used.
    """
    record = _REGISTRY.get(name) if isinstance(name, str) else None
    return record is not None and record.needs_target


def shield_applies(strategy: str, shield: bool | None = True) -> bool:
    """Return whether `decide` applies the collision shield: shielded and shield not False.

    Raises:
        SwarmClfError: For an unknown strategy.

    """
    return get_strategy(strategy).shielded and shield is not False


def markdown_table() -> str:
    """Return the strategy table of the README (Markdown), one row per registered one."""
    lines = ['| strategy | shielded | target | V | description |',
             '| --- | --- | --- | --- | --- |']
    for s in _REGISTRY.values():
        flags = ('yes' if flag else 'no' for flag in (s.shielded, s.needs_target, s.has_v))
        lines.append(f'| `{s.name}` | ' + ' | '.join(flags) + f' | {s.description} |')
    return '\n'.join(lines)


def parameter_description() -> str:
    """Return the description of the controller's ``strategy`` parameter."""
    return 'Switching law: ' + '; '.join(f'{s.name}: {s.description}'
                                         for s in _REGISTRY.values())


def decide(strategy: str, poses: np.ndarray, params: SwarmParams,
           target: np.ndarray | None = None, *, shield: bool | None = None,
           obstacles: np.ndarray | None = None,
           margins: np.ndarray | None = None,
           bounds: Bounds | Sequence[float] | None = None,
           kernel: str = 'auto', shield_margin: float = 0.0) -> LawResult:
    """Switching string of a strategy at the given poses.

    Args:
        strategy: One of STRATEGIES.
        poses: (N, 3) or (B, N, 3) poses [x, y, theta], m and rad.
        params: Robot parameters.
        target: Target p_o (2,) or (B, 2), m: required by a strategy that needs one
            ('clf_track'), optional for the other CLF strategies, ignored by 'sa'.
        shield: True or None (the default): the collision shield (`swarm_core.shield`,
            safety distance params.d_safe) on the string of a shielded strategy, nothing
            for the others (`shield_applies`); False: the law's exact string. 'sa'
            always has its own stop (bodies, 2 r).
        obstacles: (M, 2) still points the shield keeps robots d_safe + margin from
            (single run; e.g. robots whose poses stopped arriving); 'sa' stops for them.
        margins: (M,) extra distance from each obstacle, m.
        bounds: A rectangle the shield keeps every centre in (`swarm_core.shield.Bounds`,
            or xmin, xmax, ymin, ymax[, margin] in m); only where the shield applies.
        kernel: How clf_ca, clf_track and clf_predictive evaluate their law
            (`swarm_core.laws.KERNELS`): 'auto' (compiled from N = AUTO_MIN_N when numba
            is there), 'numpy', 'numba' (exact, the same strings), or 'tree' (O(N log N),
            approximate far field; clf_ca and clf_track).
        shield_margin: The shield's robust margin, m (`swarm_core.shield.shield`'s
            `margin`: a bound on each robot's position error per period); > 0 only where
            the shield applies.

    Returns:
        LawResult; sigma is the shielded string, v_dot = sum sigma_i g_i of it, and
        demoted marks the robots the shield turned to mode 0. For a strategy without V
        ('sa'), g, v and v_dot are NaN.

    Raises:
        SwarmClfError: For an unknown strategy, a missing target, bounds or a margin
            without the shield, or invalid inputs.

    """
    record = get_strategy(strategy)
    if not isinstance(kernel, str) or kernel not in KERNELS:
        raise SwarmClfError('kernel', kernel, 'one of ' + ', '.join(KERNELS))
    shielded = shield_applies(record.name, shield)
    if bounds is not None and not shielded:
        raise SwarmClfError('bounds', bounds, 'only with the shield of ' + ', '.join(
            repr(s.name) for s in _REGISTRY.values() if s.shielded) + ' (shield not False)')
    shield_margin = validate_margin(shield_margin)
    if shield_margin > 0.0 and not shielded:
        raise SwarmClfError('shield_margin', shield_margin, 'only with the shield of '
                            + ', '.join(repr(s.name) for s in _REGISTRY.values()
                                        if s.shielded) + ' (shield not False)')
    if record.needs_target and target is None:
        raise SwarmClfError('target', None,
                            f'a point [x, y] (m) for strategy {record.name!r}')
    law = record.law(poses, params, target, kernel=kernel, obstacles=obstacles,
                     margins=margins)
    if not shielded:
        return law
    safe = apply_shield(validate_poses(poses), law.sigma, params, priority=law.g,
                        obstacles=obstacles, margins=margins, bounds=bounds,
                        margin=shield_margin)
    return finish(law.g, law.v, safe.sigma, safe.demoted)


def _plain(poses: np.ndarray, params: SwarmParams, target: np.ndarray | None, *,
           kernel: str, obstacles: np.ndarray | None,
           margins: np.ndarray | None) -> LawResult:
    """Law of 'clf' (`swarm_core.laws.plain_law`; O(N), no kernel)."""
    return plain_law(poses, params, target)


def _collision_avoidance(poses: np.ndarray, params: SwarmParams, target: np.ndarray | None,
                         *, kernel: str, obstacles: np.ndarray | None,
                         margins: np.ndarray | None) -> LawResult:
    """Law of 'clf_ca' and 'clf_track' (`swarm_core.laws.collision_avoidance_law`)."""
    return collision_avoidance_law(poses, params, target, kernel=kernel)


def _predictive(poses: np.ndarray, params: SwarmParams, target: np.ndarray | None, *,
                kernel: str, obstacles: np.ndarray | None,
                margins: np.ndarray | None) -> LawResult:
    """Law of 'clf_predictive' (`swarm_core.predictive.predictive_law`)."""
    return predictive_law(poses, params, target, kernel=kernel)


def _sa(poses: np.ndarray, params: SwarmParams, target: np.ndarray | None, *,
        kernel: str, obstacles: np.ndarray | None,
        margins: np.ndarray | None) -> LawResult:
    """Law of 'sa' with its stop (`swarm_core.sa.sa_shielded`); no V: g, v, v_dot NaN."""
    safe = sa_shielded(poses, params, obstacles=obstacles, margins=margins)
    batch = safe.sigma.shape[:-1]
    return finish(np.full(safe.sigma.shape, np.nan),
                  np.full(batch, np.nan) if batch else float('nan'),
                  safe.sigma, safe.demoted)


register(Strategy(
    'clf', _plain, shielded=False, needs_target=False, has_v=True,
    description='plain aggregation CLF (eq. 8-13; eq. 14-16 with a target)'))
register(Strategy(
    'clf_ca', _collision_avoidance, shielded=True, needs_target=False, has_v=True,
    description='collision-avoidance CLF (eq. 17-23; eq. 24 with a target)'))
register(Strategy(
    'clf_track', _collision_avoidance, shielded=True, needs_target=True, has_v=True,
    description='collision-avoidance CLF tracking a target point (eq. 24)'))
register(Strategy(
    'clf_predictive', _predictive, shielded=True, needs_target=False, has_v=True,
    description='predictive collision-avoidance CLF: descent on the exact next-sample V '
                'over single-robot flips (eq. 17-23; eq. 24 with a target)'))
register(Strategy(
    'sa', _sa, shielded=False, needs_target=False, has_v=False,
    description='self-organised aggregation baseline, binary forward line-of-sight sensor',
    guard='only keeps bodies from overlapping (2 r); they may come closer'))

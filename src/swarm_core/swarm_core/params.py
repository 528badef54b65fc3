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

"""The one validated parameter set of the swarm, its error type and the pose validator.

Every node, CLI tool and core function builds its parameters through `SwarmParams`, so a
bad value is refused in one place, with a message naming the parameter, its value and
the allowed range. `PARAMETER_INFO` describes each parameter (description, unit, static
bounds, full rule) so that ROS parameter descriptors are generated from the same source.

State convention (see docs/core_api.md): poses are float64 arrays (N, 3) of
[x, y, theta] in m, m, rad, or a batch (B, N, 3); SI units everywhere.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping, NamedTuple

import numpy as np

__all__ = [
    'INTEGRATORS',
    'PARAMETER_INFO',
    'ParameterInfo',
    'SwarmClfError',
    'SwarmParams',
    'validate_modes',
    'validate_poses',
    'validate_target',
]

#: Integrators accepted by `SwarmParams.integrator`.
INTEGRATORS = ('exact', 'euler')

_MISSING = object()


def _describe_value(value: object) -> str:
    """Return a short printable form of a value for error messages."""
    if isinstance(value, np.ndarray):
        return f'array of shape {value.shape} and dtype {value.dtype}'
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + '...'


class SwarmClfError(ValueError):
    """Invalid parameter or input of the swarm core.

    The message names the parameter, its value and the allowed range, e.g.
    ``invalid d_min=0.1: allowed 2*r=0.11 <= d_min < d_bar=0.1595``.

    Attributes:
        parameter: Name of the offending parameter or input (or None).
        value: The offending value (or None).
        allowed: Human-readable allowed range or rule (or None).

    """

    def __init__(self, parameter: str, value: object = _MISSING,
                 allowed: str | None = None) -> None:
        """Build the error from (parameter, value, allowed), or from a plain message."""
        if value is _MISSING and allowed is None:
            # Plain-message form: SwarmClfError('text').
            super().__init__(parameter)
            self.parameter = None
            self.value = None
            self.allowed = None
            return
        shown = _describe_value(value)
        super().__init__(f'invalid {parameter}={shown}: allowed {allowed}')
        self.parameter = parameter
        self.value = None if value is _MISSING else value
        self.allowed = allowed


class ParameterInfo(NamedTuple):
    """Description of one `SwarmParams` field, for ROS parameter descriptors and CLIs.

    Attributes:
        name: Field name (also the ROS parameter name).
        description: One-line description.
        unit: SI unit ('' when dimensionless or a string).
        minimum: Static lower bound, or None (see `constraint` for the full rule;
            bounds marked exclusive there are refused by the validator).
        maximum: Static upper bound, or None.
        choices: Allowed values of a string parameter, else ().
        constraint: The complete rule the validator applies, in words.

    """

    name: str
    description: str
    unit: str
    minimum: float | None
    maximum: float | None
    choices: tuple[str, ...]
    constraint: str


#: name -> ParameterInfo for every field of SwarmParams, in field order.
PARAMETER_INFO: dict[str, ParameterInfo] = {
    info.name: info for info in (
        ParameterInfo('r', 'robot body radius', 'm', 0.0, None, (), '0 < r < inf'),
        ParameterInfo('d_iw', 'inter-wheel distance', 'm', 0.0, None, (),
                      '0 < d_iw < inf'),
        ParameterInfo('d_bar', 'CLF target inter-robot distance (eq. 17); default 2.9 r',
                      'm', 0.0, None, (), 'd_min < d_bar < inf'),
        ParameterInfo('d_min', 'CLF minimum inter-robot distance, pole of W (eq. 18); '
                      'default 2.1 r', 'm', 0.0, None, (), '2 r <= d_min < d_bar'),
        ParameterInfo('v_r0', 'right wheel speed in mode 0 (rotation on the spot)', 'm/s',
                      None, None, (), 'finite; v_r0 + v_l0 = 0 and v_r0 != v_l0'),
        ParameterInfo('v_l0', 'left wheel speed in mode 0 (rotation on the spot)', 'm/s',
                      None, None, (), 'finite; v_r0 + v_l0 = 0 and v_r0 != v_l0'),
        ParameterInfo('v_r1', 'right wheel speed in mode 1 (roto-translation)', 'm/s',
                      None, None, (), 'finite; v_r1 + v_l1 != 0'),
        ParameterInfo('v_l1', 'left wheel speed in mode 1 (roto-translation)', 'm/s',
                      None, None, (), 'finite; v_r1 + v_l1 != 0'),
        ParameterInfo('T', 'control and integration period (wheel speeds held)', 's',
                      0.0, None, (), '0 < T < inf'),
        ParameterInfo('integrator', 'integration of one period: exact arc or forward '
                      'Euler', '', None, None, INTEGRATORS, 'one of ' + ', '.join(INTEGRATORS)),
        ParameterInfo('d_safe', 'safety distance of the collision shield: no pair comes '
                      'closer within a period; default d_min', 'm', 0.0, None, (),
                      '2 r <= d_safe < inf'),
    )
}

# Relative tolerance for "v_r0 + v_l0 = 0" (mode 0 must not translate).
_ZERO_TOL = 1e-12


def _as_float(name: str, value: object) -> float:
    """Convert a parameter to a finite float or raise SwarmClfError."""
    if isinstance(value, (bool, np.bool_)) or isinstance(value, str):
        raise SwarmClfError(name, value, 'a finite real number')
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise SwarmClfError(name, value, 'a finite real number') from None
    if not math.isfinite(out):
        raise SwarmClfError(name, value, 'a finite real number')
    return out


@dataclasses.dataclass(frozen=True)
class SwarmParams:
    """Robot and controller parameters, Table 1 of the paper by default.

    Attributes:
        r: Robot body radius, m (> 0).
        d_iw: Inter-wheel distance, m (> 0).
        d_bar: CLF target distance d_bar, m; None (default) means 2.9 r.
            Must satisfy d_min < d_bar.
        d_min: Pole d_min of the weight W (eq. 18), m; None (default) means 2.1 r.
            Must satisfy 2 r <= d_min < d_bar.
        v_r0: Right wheel speed of mode 0, m/s (mode 0 rotates on the spot:
            v_r0 + v_l0 = 0, v_r0 != v_l0).
        v_l0: Left wheel speed of mode 0, m/s.
        v_r1: Right wheel speed of mode 1, m/s (mode 1 must translate:
            v_r1 + v_l1 != 0).
        v_l1: Left wheel speed of mode 1, m/s.
        T: Control period, s (> 0); wheel speeds are held over each period.
        integrator: 'exact' (arc integration) or 'euler' (forward Euler).
        d_safe: Safety distance of the collision shield (`swarm_core.shield`), m; None
            (default) means d_min. Must satisfy 2 r <= d_safe.

    Raises:
        SwarmClfError: In construction, for any invalid value.

    """

    r: float = 0.055
    d_iw: float = 0.105
    d_bar: float = None  # type: ignore[assignment]  # resolved to 2.9 r
    d_min: float = None  # type: ignore[assignment]  # resolved to 2.1 r
    v_r0: float = -0.2
    v_l0: float = 0.2
    v_r1: float = -0.2
    v_l1: float = -0.14
    T: float = 0.033
    integrator: str = 'exact'
    d_safe: float = None  # type: ignore[assignment]  # resolved to d_min

    def __post_init__(self) -> None:
        """Resolve the d_bar/d_min/d_safe defaults, convert to float and validate."""
        setter = object.__setattr__
        r = _as_float('r', self.r)
        if r <= 0.0:
            raise SwarmClfError('r', self.r, '0 < r < inf (m)')
        setter(self, 'r', r)
        d_iw = _as_float('d_iw', self.d_iw)
        if d_iw <= 0.0:
            raise SwarmClfError('d_iw', self.d_iw, '0 < d_iw < inf (m)')
        setter(self, 'd_iw', d_iw)
        d_bar = 2.9 * r if self.d_bar is None else _as_float('d_bar', self.d_bar)
        d_min = 2.1 * r if self.d_min is None else _as_float('d_min', self.d_min)
        if not 2.0 * r <= d_min < d_bar:
            raise SwarmClfError('d_min', d_min,
                                f'2*r={2.0 * r!r} <= d_min < d_bar={d_bar!r} (m)')
        setter(self, 'd_bar', d_bar)
        setter(self, 'd_min', d_min)
        for name in ('v_r0', 'v_l0', 'v_r1', 'v_l1'):
            setter(self, name, _as_float(name, getattr(self, name)))
        scale0 = max(abs(self.v_r0), abs(self.v_l0))
        if abs(self.v_r0 + self.v_l0) > _ZERO_TOL * scale0:
            raise SwarmClfError(
                'v_l0', self.v_l0,
                f'v_l0 = -v_r0 = {-self.v_r0!r} (mode 0 rotates on the spot; the laws '
                'assume it does not translate)')
        if scale0 == 0.0:
            raise SwarmClfError('v_r0', self.v_r0,
                                'v_r0 != 0 (mode 0 must rotate, v_r0 = -v_l0 != 0)')
        if self.v_r1 + self.v_l1 == 0.0:
            raise SwarmClfError('v_l1', self.v_l1,
                                f'v_l1 != -v_r1 = {-self.v_r1!r} (mode 1 must translate)')
        T = _as_float('T', self.T)
        if T <= 0.0:
            raise SwarmClfError('T', self.T, '0 < T < inf (s)')
        setter(self, 'T', T)
        if self.integrator not in INTEGRATORS:
            raise SwarmClfError('integrator', self.integrator,
                                'one of ' + ', '.join(repr(i) for i in INTEGRATORS))
        d_safe = d_min if self.d_safe is None else _as_float('d_safe', self.d_safe)
        if d_safe < 2.0 * r:
            raise SwarmClfError('d_safe', d_safe, f'2*r={2.0 * r!r} <= d_safe (m)')
        setter(self, 'd_safe', d_safe)

    # -- derived quantities -------------------------------------------------------------

    @property
    def v_t0(self) -> float:
        """Forward speed of mode 0, (v_r0 + v_l0) / 2, m/s (0: rotation on the spot)."""
        return 0.5 * (self.v_r0 + self.v_l0)

    @property
    def v_t1(self) -> float:
        """Forward speed of mode 1, (v_r1 + v_l1) / 2, m/s (negative with Table 1)."""
        return 0.5 * (self.v_r1 + self.v_l1)

    @property
    def omega0(self) -> float:
        """Angular speed of mode 0, (v_r0 - v_l0) / d_iw, rad/s."""
        return (self.v_r0 - self.v_l0) / self.d_iw

    @property
    def omega1(self) -> float:
        """Angular speed of mode 1, (v_r1 - v_l1) / d_iw, rad/s."""
        return (self.v_r1 - self.v_l1) / self.d_iw

    @property
    def R1(self) -> float:  # noqa: N802 (the paper's symbol)
        """Signed mode-1 turning radius v_t1 / omega1, m (inf when omega1 = 0)."""
        if self.omega1 == 0.0:
            return math.inf
        return self.v_t1 / self.omega1

    @property
    def d_bar_factor(self) -> float:
        """Return the ratio d_bar / r (2.9 in the paper)."""
        return self.d_bar / self.r

    @property
    def d_min_factor(self) -> float:
        """Return the ratio d_min / r (2.1 in the paper)."""
        return self.d_min / self.r

    # -- construction and export --------------------------------------------------------

    @classmethod
    def paper(cls) -> SwarmParams:
        """Return the parameters of Table 1 (the defaults)."""
        return cls()

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> SwarmParams:
        """Build from a mapping of field names to values; missing fields take defaults.

        Args:
            values: Mapping whose keys are field names (see `PARAMETER_INFO`).

        Returns:
            The validated parameter set.

        Raises:
            SwarmClfError: For an unknown key or an invalid value.

        """
        unknown = sorted(set(values) - set(PARAMETER_INFO))
        if unknown:
            raise SwarmClfError('parameter name', unknown[0],
                                'one of ' + ', '.join(PARAMETER_INFO))
        return cls(**dict(values))

    def to_dict(self) -> dict[str, Any]:
        """Return every field (d_bar, d_min and d_safe resolved) as a plain dict."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def replace(self, **changes: Any) -> SwarmParams:
        """Return a validated copy with some fields changed (dataclasses.replace)."""
        unknown = sorted(set(changes) - set(PARAMETER_INFO))
        if unknown:
            raise SwarmClfError('parameter name', unknown[0],
                                'one of ' + ', '.join(PARAMETER_INFO))
        return dataclasses.replace(self, **changes)


def validate_poses(poses: object, n: int | None = None, *,
                   batch: bool | None = None, name: str = 'poses') -> np.ndarray:
    """Check and convert poses to a float64 array.

    Args:
        poses: Array-like (N, 3) of [x, y, theta] (m, m, rad), or a batch (B, N, 3).
        n: Required number of robots, or None for any N >= 2.
        batch: True to require (B, N, 3), False to require (N, 3), None for either.
        name: Name used in error messages.

    Returns:
        The poses as a float64 ndarray of the same shape (a view when already float64).

    Raises:
        SwarmClfError: For a wrong shape, N < 2, a wrong N, or NaN/inf entries.

    """
    try:
        arr = np.asarray(poses, dtype=np.float64)
    except (TypeError, ValueError):
        raise SwarmClfError(name, poses, 'a real array of shape (N, 3) or (B, N, 3)') from None
    ndims = {True: (3,), False: (2,), None: (2, 3)}[batch]
    shape_rule = {True: '(B, N, 3)', False: '(N, 3)', None: '(N, 3) or (B, N, 3)'}[batch]
    if arr.ndim not in ndims or arr.shape[-1] != 3 or (arr.ndim == 3 and arr.shape[0] < 1):
        raise SwarmClfError(f'{name} shape', arr.shape, f'{shape_rule} of [x, y, theta]')
    count = arr.shape[-2]
    if count < 2:
        raise SwarmClfError(f'number of robots N in {name}', count, 'N >= 2')
    if n is not None and count != n:
        raise SwarmClfError(f'number of robots N in {name}', count, f'N = {n}')
    if not np.isfinite(arr).all():
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise SwarmClfError(f'{name}[{", ".join(str(int(i)) for i in bad)}]',
                            float(arr[tuple(bad)]), 'a finite value')
    return arr


def validate_modes(modes: object, shape: tuple[int, ...], *, name: str = 'modes') -> np.ndarray:
    """Check and convert a switching string to a bool array of a given shape.

    Args:
        modes: Array-like of bools (or 0/1 integers), True = mode 1.
        shape: Required shape, (N,) or (B, N).
        name: Name used in error messages.

    Returns:
        The modes as a bool ndarray.

    Raises:
        SwarmClfError: For a wrong shape or values other than 0/1.

    """
    arr = np.asarray(modes)
    if arr.shape != tuple(shape):
        raise SwarmClfError(f'{name} shape', arr.shape, f'{tuple(shape)}')
    if arr.dtype != np.bool_:
        if arr.dtype.kind not in 'iuf' or not np.isin(arr, (0, 1)).all():
            raise SwarmClfError(name, arr, 'booleans or 0/1 values')
        arr = arr.astype(np.bool_)
    return arr


def validate_target(target: object, batch_shape: tuple[int, ...] = (),
                    *, name: str = 'target') -> np.ndarray:
    """Check and convert a target point p_o to a float64 array.

    Args:
        target: Array-like (2,) [x, y] in m, or (B, 2) with one target per batch run.
        batch_shape: () for single runs or (B,) for a batch of B runs.
        name: Name used in error messages.

    Returns:
        A float64 array of shape (2,) or batch_shape + (2,).

    Raises:
        SwarmClfError: For a wrong shape or a non-finite entry.

    """
    try:
        arr = np.asarray(target, dtype=np.float64)
    except (TypeError, ValueError):
        raise SwarmClfError(name, target, 'a real array [x, y]') from None
    if arr.shape != (2,) and arr.shape != tuple(batch_shape) + (2,):
        allowed = '(2,)' if not batch_shape else f'(2,) or {tuple(batch_shape) + (2,)}'
        raise SwarmClfError(f'{name} shape', arr.shape, allowed)
    if not np.isfinite(arr).all():
        raise SwarmClfError(name, arr.tolist() if arr.size <= 4 else arr, 'finite values')
    return arr

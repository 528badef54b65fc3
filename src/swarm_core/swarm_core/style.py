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

"""The one visual style of the swarm views: the figures, the animations and the markers.

Pure (no matplotlib, no message package), so the live marker builder and the offline
plots share it, and what they show of a state: `link_pairs` (the kappa graph's links and
the overlapping pairs) and `status_text`. Colours are hex strings (matplotlib takes them
as they are); `rgba` turns one into the (r, g, b, a) floats of a std_msgs/ColorRGBA.
"""

from __future__ import annotations

import math

import numpy as np
from swarm_core.metrics import close_pairs

__all__ = [
    'CLOSE_FACTOR', 'CLOSE_PAIR_COLOR', 'FADED_COLOR', 'HEADING_COLOR', 'HEADING_LENGTH',
    'LINK_COLOR', 'LINK_FACTOR', 'MODE_COLORS', 'MODE_LABELS', 'REFERENCE_COLOR',
    'SERIES_COLOR', 'SPREAD_COLOR', 'TARGET_COLOR', 'UNKNOWN_MODE_COLOR', 'link_pairs', 'rgba',
    'status_text',
]

#: Pairs closer than LINK_FACTOR r are linked (the kappa adjacency of eq. 26).
LINK_FACTOR = 4.0
#: Pairs closer than CLOSE_FACTOR r overlap (a collision), drawn in red.
CLOSE_FACTOR = 2.0

#: Length of a heading arrow, in multiples of r (from the robot's centre).
HEADING_LENGTH = 1.6

#: Disc colour by mode: mode 0 (rotate in place), mode 1 (roto-translate).
MODE_COLORS = ('#1f77b4', '#ff7f0e')
#: Legend text of each mode.
MODE_LABELS = ('mode 0 (rotate)', 'mode 1 (roto-translate)')
#: Disc colour of a robot whose mode is not known (no decision seen yet).
UNKNOWN_MODE_COLOR = '#9e9e9e'
#: Heading arrows.
HEADING_COLOR = '#222222'
#: Links of the kappa graph: pairs closer than 4 r.
LINK_COLOR = '#7f7f7f'
#: Pairs closer than 2 r: bodies overlap (a collision).
CLOSE_PAIR_COLOR = '#d62728'
#: The clf_track target point.
TARGET_COLOR = '#9467bd'
#: The paper's reference lines: kappa = 1 and delta*.
REFERENCE_COLOR = '#2ca02c'
#: A metric over time (the mean over runs in Fig. 5).
SERIES_COLOR = '#1f77b4'
#: The min / max band over runs (Fig. 5).
SPREAD_COLOR = '#d62728'
#: A metric's whole course, behind the part an animation has reached.
FADED_COLOR = '#d9d9d9'


def rgba(color: str, alpha: float = 1.0) -> tuple[float, float, float, float]:
    """Return a '#rrggbb' colour as (r, g, b, a) floats in [0, 1].

    Raises:
        ValueError: `color` is not of the form '#rrggbb', or alpha is outside [0, 1].

    """
    if not (isinstance(color, str) and len(color) == 7 and color[0] == '#'):
        raise ValueError(f'colour {color!r} is not of the form #rrggbb')
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f'alpha={alpha!r}: allowed 0 <= alpha <= 1')
    r, g, b = (int(color[k:k + 2], 16) / 255.0 for k in (1, 3, 5))
    return r, g, b, float(alpha)


def _number(value: float | None, digits: int) -> str:
    if value is None or not math.isfinite(value):
        return '-'
    return f'{value:.{digits}f}'


def status_text(t: float | None, kappa: float | None, delta_tilde: float | None,
                eta: float | None) -> str:
    """Return the status line of a state: t [s], kappa, delta~ and eta [%].

    A value that is None or not finite is shown as '-'.
    """
    return (f't = {_number(t, 2)} s   kappa = {_number(kappa, 3)}   '
            f'delta~ = {_number(delta_tilde, 2)}   eta = {_number(eta, 1)} %')


def link_pairs(positions: np.ndarray, r: float) -> tuple[np.ndarray, np.ndarray]:
    """Return the links and the overlapping pairs of a state.

    Args:
        positions: (N, 2) or (N, 3) positions, m (a third column is ignored).
        r: Robot radius, m.

    Returns:
        (links, close): int arrays (L, 2) and (C, 2) of pairs i < j; links are closer
        than 4 r and at least 2 r apart, close are closer than 2 r. Their union is the
        adjacency of kappa (eq. 26, `swarm_core.metrics.close_pairs`).

    """
    positions = np.asarray(positions, dtype=np.float64)[:, :2]
    i, j = close_pairs(positions, LINK_FACTOR * r)
    pairs = np.stack([i, j], axis=1).astype(np.int64).reshape(-1, 2)
    d = np.hypot(*(positions[pairs[:, 0]] - positions[pairs[:, 1]]).T)
    close = d < CLOSE_FACTOR * r
    return pairs[~close], pairs[close]

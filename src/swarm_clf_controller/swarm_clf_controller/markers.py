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

"""The swarm as a visualization_msgs/MarkerArray for RViz and Foxglove (pure builder).

`build_markers` turns one pose set into the markers of ``/swarm/markers``; it creates
no node. Every array is

- a DELETEALL marker first, then the markers of this state, each with lifetime 0
  (forever): a viewer drops what the previous array showed (links that broke, robots that
  left) and keeps the last state on screen when the run stops or a bag is paused;
- ns ``robots``, id i: robot i as a flat disc (CYLINDER) of radius r, coloured by its
  mode (`style.MODE_COLORS`; grey while its mode is not known);
- ns ``headings``, id i: its heading (ARROW, 1.6 r long, from its centre);
- ns ``links``, id 0: one LINE_LIST of the pairs closer than 4 r and at least 2 r apart,
  ns ``close_pairs``, id 0: one LINE_LIST, red, of the pairs closer than 2 r (bodies
  overlapping). Together they are the kappa graph (`style.link_pairs`, the adjacency of
  eq. 26). An empty list is left out;
- ns ``target``, id 0: the target of a strategy that needs one, e.g. clf_track (SPHERE
  of diameter r), when given;
- ns ``status``, id 0: a TEXT_VIEW_FACING above the swarm with t, kappa, delta~ and eta.

Ids and namespaces are the same in every array, so a viewer updates the markers in place.
Lengths are in m, in the frame `frame_id` (the poses' frame, 'world' by default), z up.
"""

from __future__ import annotations

from typing import Sequence

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point
import numpy as np
from std_msgs.msg import ColorRGBA
from swarm_core import style
from swarm_core.geometry import yaw_to_quaternion
from swarm_core.params import SwarmClfError, SwarmParams, validate_modes, validate_target
from swarm_ros.messages import time_from_ns
from visualization_msgs.msg import Marker, MarkerArray

__all__ = ['NAMESPACES', 'build_markers']

#: The topic of the swarm's markers (relative, as every topic of the graph: /swarm/markers
#: in the root namespace), and its type.

#: Namespaces of the markers, in array order (after the DELETEALL marker).
NAMESPACES = ('robots', 'headings', 'links', 'close_pairs', 'target', 'status')

#: Disc height, arrow width, line width and text height, as multiples of r.
_DISC_HEIGHT = 0.2
_ARROW_WIDTH = 0.25
_LINE_WIDTH = 0.15
_TEXT_HEIGHT = 1.5


def _color(hex_color: str, alpha: float = 1.0) -> ColorRGBA:
    r, g, b, a = style.rgba(hex_color, alpha)
    return ColorRGBA(r=r, g=g, b=b, a=a)


def _check_poses(poses: object) -> np.ndarray:
    try:
        arr = np.asarray(poses, dtype=np.float64)
    except (TypeError, ValueError):
        raise SwarmClfError('poses', poses, 'a real array of shape (N, 3)') from None
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise SwarmClfError('poses shape', arr.shape, '(N, 3) of [x, y, theta]')
    if not np.isfinite(arr).all():
        raise SwarmClfError('poses', 'a non-finite value', 'finite values')
    return arr


def build_markers(poses: np.ndarray, modes: np.ndarray | None, params: SwarmParams, *,
                  ids: Sequence[int] | np.ndarray | None = None,
                  target: Sequence[float] | np.ndarray | None = None,
                  t: float | None = None, kappa: float | None = None,
                  delta_tilde: float | None = None, eta: float | None = None,
                  frame_id: str = 'world', stamp_ns: int = 0) -> MarkerArray:
    """Return the MarkerArray of one state (see the module docstring for its content).

    Args:
        poses: (N, 3) [x, y, theta] in m, m, rad; N >= 1.
        modes: (N,) bool, True = mode 1; None when not known (grey discs).
        params: The robot model (r).
        ids: The robots' indices (N,), the ids of their markers; default 0..N-1.
        target: The target [x, y] in m (of a strategy that needs one), or None.
        t: Time shown, s (e.g. since the run's start); None: '-'.
        kappa: kappa shown; None: '-'.
        delta_tilde: delta~ shown; None: '-'.
        eta: eta shown, percent; None: '-'.
        frame_id: Frame of every marker.
        stamp_ns: Header stamp of every marker, ns (the poses' stamp).

    Returns:
        The MarkerArray.

    Raises:
        SwarmClfError: Poses not (N, 3) or not finite, modes or ids of the wrong shape,
            a non-finite target.

    """
    poses = _check_poses(poses)
    n = poses.shape[0]
    if modes is not None:
        modes = validate_modes(modes, (n,))
    marker_ids = np.arange(n) if ids is None else np.asarray(ids)
    if marker_ids.shape != (n,) or marker_ids.dtype.kind not in 'iu':
        raise SwarmClfError('ids shape', marker_ids.shape, f'({n},) integers')
    if target is not None:
        target = validate_target(target)
    r = float(params.r)
    stamp = time_from_ns(stamp_ns)
    forever = Duration(sec=0, nanosec=0)

    def marker(ns: str, marker_id: int, kind: int) -> Marker:
        m = Marker(ns=ns, id=int(marker_id), type=kind, action=Marker.ADD)
        m.header.frame_id = frame_id
        m.header.stamp = stamp
        m.lifetime = forever
        m.pose.orientation.w = 1.0
        return m

    clear = Marker(action=Marker.DELETEALL)
    clear.header.frame_id = frame_id
    clear.header.stamp = stamp
    out = [clear]
    height = _DISC_HEIGHT * r
    if modes is None:
        colors = [_color(style.UNKNOWN_MODE_COLOR, 0.85)] * n
    else:
        by_mode = [_color(c, 0.85) for c in style.MODE_COLORS]
        colors = [by_mode[int(m)] for m in modes]
    qx, qy, qz, qw = yaw_to_quaternion(poses[:, 2])
    for k in range(n):
        disc = marker('robots', marker_ids[k], Marker.CYLINDER)
        disc.pose.position.x, disc.pose.position.y = float(poses[k, 0]), float(poses[k, 1])
        disc.pose.position.z = 0.5 * height
        disc.scale.x = disc.scale.y = 2.0 * r
        disc.scale.z = height
        disc.color = colors[k]
        out.append(disc)
    for k in range(n):
        arrow = marker('headings', marker_ids[k], Marker.ARROW)
        arrow.pose.position.x, arrow.pose.position.y = float(poses[k, 0]), float(poses[k, 1])
        arrow.pose.position.z = height
        arrow.pose.orientation.z, arrow.pose.orientation.w = float(qz[k]), float(qw[k])
        arrow.scale.x = style.HEADING_LENGTH * r
        arrow.scale.y = arrow.scale.z = _ARROW_WIDTH * r
        arrow.color = _color(style.HEADING_COLOR)
        out.append(arrow)
    links, close = style.link_pairs(poses, r)
    for ns, pairs, hex_color in (('links', links, style.LINK_COLOR),
                                 ('close_pairs', close, style.CLOSE_PAIR_COLOR)):
        if not len(pairs):
            continue
        lines = marker(ns, 0, Marker.LINE_LIST)
        lines.scale.x = _LINE_WIDTH * r
        lines.color = _color(hex_color)
        lines.points = [Point(x=float(poses[i, 0]), y=float(poses[i, 1]), z=height)
                        for i in pairs.ravel()]
        out.append(lines)
    if target is not None:
        dot = marker('target', 0, Marker.SPHERE)
        dot.pose.position.x, dot.pose.position.y = float(target[0]), float(target[1])
        dot.pose.position.z = 0.5 * r
        dot.scale.x = dot.scale.y = dot.scale.z = r
        dot.color = _color(style.TARGET_COLOR)
        out.append(dot)
    text = marker('status', 0, Marker.TEXT_VIEW_FACING)
    text.pose.position.x = float(poses[:, 0].mean())
    text.pose.position.y = float(poses[:, 1].max()) + 4.0 * r
    text.pose.position.z = 2.0 * r
    text.scale.z = _TEXT_HEIGHT * r
    text.color = _color(style.HEADING_COLOR)
    text.text = style.status_text(t, kappa, delta_tilde, eta)
    out.append(text)
    return MarkerArray(markers=out)

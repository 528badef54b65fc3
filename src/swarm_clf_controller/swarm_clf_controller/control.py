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

"""The controller's logic that needs no ROS: its parameters' meaning, stale obstacles, logs.

controller_node keeps the graph (subscriptions, timers, publishers); this module holds
what it computes from its parameter values and its records of past poses, so that it can
be read and tested without a node.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from swarm_core.latency import PlantLatency
from swarm_core.links import LinkConfig
from swarm_core.params import SwarmClfError, SwarmParams, validate_target
from swarm_core.shield import Bounds, validate_bounds
from swarm_core.strategies import get_strategy, needs_target, shield_applies
from swarm_ros.wiring import robot_params

__all__ = ['BEHIND_LOG_PERIOD', 'Backlog', 'control_config', 'link_config', 'plant_latency',
           'stale_obstacles', 'too_close_warning']

#: Wall time within which a second episode of dropping old pose sets is not logged [s].
BEHIND_LOG_PERIOD = 5.0


def control_config(values: dict) -> tuple[SwarmParams, str, np.ndarray | None,
                                          Bounds | None]:
    """Validate a full set of parameter values; return (model, strategy, target, bounds).

    The target is None unless the strategy needs one (`swarm_core.strategies`); the
    bounds are None when the parameter is empty.

    Raises:
        SwarmClfError: A value, or a combination of values, is not allowed.

    """
    target = None
    if needs_target(values['strategy']):
        target = validate_target((values['target_x'], values['target_y']))
    bounds = None
    if len(values['bounds']):
        if len(values['bounds']) != 4:
            raise SwarmClfError('bounds', list(values['bounds']),
                                '[xmin, xmax, ymin, ymax] in m, or empty')
        bounds = validate_bounds((*values['bounds'], values['bounds_margin']))
    return robot_params(values), values['strategy'], target, bounds


def link_config(values: dict) -> LinkConfig | None:
    """Return the imperfect links of the controller's parameters, or None if ideal.

    Raises:
        SwarmClfError: A link parameter out of range, or links with decide_on clock.

    """
    config = LinkConfig.from_parameters(values)
    if config.ideal:
        return None
    if values['decide_on'] == 'clock':
        raise SwarmClfError('imperfect links (pose_delay, bit_delay, pose_loss, bit_loss, '
                            'pose_noise, heading_noise, compensate) count samples: they need '
                            'decide_on stamps, not clock')
    return config


def plant_latency(values: dict, params: SwarmParams) -> PlantLatency | None:
    """Return the compensation of the plant's pose latency, or None without latency.

    It composes with the imperfect links: the poses are first brought forward to the
    current step through the bits the robots applied (those the node sent, after the
    links' downlink), so that the links then act on the poses of now, as on an ideal
    plant's.

    Raises:
        SwarmClfError: A negative latency, or a latency with decide_on clock (whose poses
            are brought to the decision time from their stamps already).

    """
    latency = values['plant_latency']
    compensation = PlantLatency(params, latency, values['num_robots'])
    if not latency:
        return None
    if values['decide_on'] == 'clock':
        raise SwarmClfError(f'plant_latency = {latency} counts periods of pose sets: it needs '
                            'decide_on stamps, not clock (decide_on clock brings each pose '
                            'to the decision time from its own stamp)')
    return compensation


def too_close_warning(last_xy: np.ndarray, params: SwarmParams, strategy: str,
                      shield: bool) -> str | None:
    """Return, for a change of law, which pair is below d_min and what keeps it apart.

    Args:
        last_xy: (N, 2) last known position of each robot (NaN: none yet), m.
        params: The robot model (d_min).
        strategy: The new strategy's name.
        shield: The new value of the shield parameter.

    Returns:
        The warning, or None when fewer than two robots are known or no pair is below
        d_min.

    """
    known = ~np.isnan(last_xy[:, 0])
    if known.sum() < 2:
        return None
    xy = last_xy[known]
    d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
    d[np.diag_indices_from(d)] = np.inf
    if d.min() >= params.d_min:
        return None
    i, j = np.unravel_index(np.argmin(d), d.shape)
    robots = np.flatnonzero(known)[[i, j]].tolist()
    record = get_strategy(strategy)
    if shield_applies(strategy, shield):
        guard = ('the collision shield moves neither closer, though the law attracts '
                 'below d_min: they stay where they are until another robot moves')
    elif record.guard:
        guard = f'{strategy} {record.guard}'
    else:
        guard = 'no shield is active: below d_min the law attracts, they may collide'
    return (f'strategy {strategy} (shield {"on" if shield else "off"}) starts with robots '
            f'{robots[0]} and {robots[1]} {d.min():.4g} m apart, below d_min = '
            f'{params.d_min:.4g} m: {guard}')


def stale_obstacles(stale: np.ndarray, stamp_ns: int, last_xy: np.ndarray,
                    last_stamp: np.ndarray, timeout: float,
                    params: SwarmParams) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Return the last positions of the stale robots and how far they may be from them.

    A robot that stopped reporting may have moved at most |v_t1| per second since its
    last pose, and may move during the coming period too; after `timeout` (in the poses'
    time) it is dropped.

    Args:
        stale: Indices of the stale robots of the pose set.
        stamp_ns: The pose set's stamp, ns.
        last_xy: (N, 2) last known position of each robot (NaN: none yet), m.
        last_stamp: (N,) stamp of each robot's last known position, ns.
        timeout: stale_obstacle_timeout, s.
        params: The robot model (v_t1, T).

    Returns:
        (M, 2) obstacles and (M,) margins [m], or (None, None) when there is none.

    """
    if len(stale) == 0:
        return None, None  # the usual step: nobody stale, no array work
    stale = stale[~np.isnan(last_xy[stale, 0])]
    if stale.size == 0:
        return None, None
    age = (stamp_ns - last_stamp[stale]) * 1e-9
    keep = age <= timeout
    if not keep.any():
        return None, None
    reach = abs(params.v_t1) * (age[keep] + params.T)
    return last_xy[stale[keep]], reach


@dataclass
class _Episode:
    """One episode of dropping pose sets: its start [s], count, oldest age [s], if said."""

    since: float
    report: bool
    dropped: int = 0
    oldest: float = 0.0


class Backlog:
    """What to say about dropping old pose sets: once when it starts, once when caught up.

    A new episode within `log_period` of the last one reported is counted, not logged:
    the next report includes it.
    """

    def __init__(self, log_period: float = BEHIND_LOG_PERIOD) -> None:
        self.log_period = log_period
        self._episode: _Episode | None = None
        self._logged = -log_period
        #: Episodes not reported, and the sets they dropped.
        self._quiet = [0, 0]

    def drop(self, stamp_ns: int, why: str, age: float | None, now: float) -> str | None:
        """Count a dropped set (stamp, why, age [s] or None, at wall time now [s]).

        Returns:
            The warning to log when this drop starts a reported episode, else None.

        """
        message = None
        if self._episode is None:
            report = now - self._logged >= self.log_period
            self._episode = _Episode(since=now, report=report)
            if report:
                self._logged = now
                message = (f'behind: dropping the pose set stamped {stamp_ns} ns ({why}); '
                           'old pose sets are dropped, not decided on, until the node has '
                           'caught up')
        self._episode.dropped += 1
        if age is not None:
            self._episode.oldest = max(self._episode.oldest, age)
        return message

    def caught_up(self, stamp_ns: int, now: float, dropped_total: int) -> str | None:
        """End the episode, if any, at a set decided on (stamp, wall time now [s]).

        Returns:
            The line to log when a reported episode ends, else None.

        """
        behind, self._episode = self._episode, None
        if behind is None:
            return None
        if not behind.report:
            self._quiet[0] += 1
            self._quiet[1] += behind.dropped
            return None
        oldest = f', the oldest {behind.oldest:.3f} s old' if behind.oldest else ''
        quiet = (f'; before it, {self._quiet[0]} shorter episodes dropped {self._quiet[1]}'
                 if self._quiet[0] else '')
        self._quiet = [0, 0]
        return (f'caught up: dropped {behind.dropped} pose sets{oldest}, over '
                f'{now - behind.since:.3f} s; deciding again from the set stamped '
                f'{stamp_ns} ns ({dropped_total} dropped in all{quiet})')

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

"""Tests of the controller's logic that needs no node (`swarm_clf_controller.control`)."""

from __future__ import annotations

import numpy as np
from swarm_clf_controller.control import Backlog, stale_obstacles, too_close_warning
from swarm_core.params import SwarmParams

P = SwarmParams()


def test_the_too_close_warning_says_what_keeps_the_pair_apart():
    xy = np.array([[0.0, 0.0], [0.1, 0.0], [np.nan, np.nan], [1.0, 1.0]])
    head = (f'starts with robots 0 and 1 0.1 m apart, below d_min = {P.d_min:.4g} m: ')
    assert too_close_warning(xy, P, 'clf_ca', True) == (
        'strategy clf_ca (shield on) ' + head + 'the collision shield moves neither closer, '
        'though the law attracts below d_min: they stay where they are until another robot '
        'moves')
    assert too_close_warning(xy, P, 'sa', True) == (
        'strategy sa (shield on) ' + head + 'sa only keeps bodies from overlapping (2 r); '
        'they may come closer')
    for strategy, shield in (('clf', True), ('clf_ca', False)):
        assert too_close_warning(xy, P, strategy, shield).endswith(
            'no shield is active: below d_min the law attracts, they may collide')
    assert too_close_warning(xy * 10, P, 'clf', True) is None
    assert too_close_warning(xy[2:], P, 'clf', True) is None


def test_stale_robots_are_obstacles_until_the_timeout():
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [np.nan, np.nan]])
    stamps = np.array([0, 2_000_000_000, 0], dtype=np.int64)
    obstacles, margins = stale_obstacles(np.array([0, 1, 2]), 3_000_000_000, xy, stamps,
                                         2.0, P)
    np.testing.assert_array_equal(obstacles, [[1.0, 0.0]])
    np.testing.assert_allclose(margins, [abs(P.v_t1) * (1.0 + P.T)])
    assert stale_obstacles(np.array([2]), 0, xy, stamps, 2.0, P) == (None, None)


def test_the_backlog_is_said_once_when_it_starts_and_once_when_caught_up():
    log = Backlog(log_period=5.0)
    assert log.caught_up(1, 0.0, 0) is None
    assert log.drop(10, 'old', 0.25, now=100.0).startswith(
        'behind: dropping the pose set stamped 10 ns (old); ')
    assert log.drop(11, 'old', 0.5, now=100.1) is None
    assert log.caught_up(12, 101.0, 2) == (
        'caught up: dropped 2 pose sets, the oldest 0.500 s old, over 1.000 s; deciding '
        'again from the set stamped 12 ns (2 dropped in all)')
    # A new episode within the log period is counted, then reported with the next one.
    assert log.drop(13, 'old', None, now=102.0) is None
    assert log.caught_up(14, 102.5, 3) is None
    assert log.drop(15, 'queued', None, now=110.0) is not None
    assert log.caught_up(16, 110.5, 4) == (
        'caught up: dropped 1 pose sets, over 0.500 s; deciding again from the set stamped '
        '16 ns (4 dropped in all; before it, 1 shorter episodes dropped 1)')

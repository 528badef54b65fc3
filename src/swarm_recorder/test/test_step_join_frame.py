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

"""StepJoin.store_frame keeps a frame's rows exactly as `store` of each of its robots."""

from __future__ import annotations

import numpy as np
from swarm_recorder.step_join import StepJoin


def _steps(join: StepJoin, now: float) -> list[tuple]:
    return [(s.stamp_ns, s.decision, s.robots.dtype.str, s.robots.tolist(), s.decided,
             None if s.rows is None else (s.rows.dtype.str, s.rows.shape, s.rows.tobytes()))
            for s in join.take(now, timeout=1.0)]


def test_a_frame_stored_at_once_equals_its_rows_stored_one_by_one():
    rng = np.random.default_rng(23)
    for trial in range(40):
        n = int(rng.integers(2, 9))
        limit_rows = int(rng.integers(n, 6 * n))
        one = StepJoin(n, max_pending=2, row_budget=limit_rows)
        each = StepJoin(n, max_pending=2, row_budget=limit_rows)
        floor = -1
        for k in range(25):
            stamp = int(rng.choice([k * 10, k * 10 - 25, k * 10]))
            robots = np.sort(rng.choice(n, size=int(rng.integers(0, n + 1)), replace=False))
            rows = rng.normal(size=(robots.size, 6))
            if rng.random() < 0.2:
                floor = stamp - 10  # the recorder has measured up to there
            one.store_frame(robots, stamp, rows, floor)
            for i, row in zip(robots.tolist(), rows):
                each.store(i, stamp, row, floor)
            if rng.random() < 0.6:
                stale = rng.choice(n, size=int(rng.integers(0, 2)), replace=False).tolist()
                one.decide(stamp, f'd{k}', stale, now=float(k))
                each.decide(stamp, f'd{k}', stale, now=float(k))
            now = float(k) + float(rng.choice([0.0, 2.0]))
            assert _steps(one, now) == _steps(each, now), (trial, k)
            assert sorted(one.rows) == sorted(each.rows), (trial, k)
            assert one.robot_newest.tolist() == each.robot_newest.tolist(), (trial, k)


def test_the_rows_taken_are_copies_in_robot_order():
    join: StepJoin[str] = StepJoin(4, max_pending=2, row_budget=40)
    rows = np.arange(12.0).reshape(3, 4)
    join.store_frame(np.array([0, 2, 3]), 5, rows, floor_ns=-1)
    join.decide(5, 'd', stale=[1], now=0.0)
    rows[:] = -1.0  # the caller's array changes after the store: the join keeps its own
    (step,) = list(join.take(now=0.0, timeout=1.0))
    assert step.robots.tolist() == [0, 2, 3] and step.decided == 3
    assert step.rows.tolist() == np.arange(12.0).reshape(3, 4).tolist()

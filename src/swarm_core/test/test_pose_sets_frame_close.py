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

"""A full frame closes its set at once: the same bits as its poses joined one by one."""

from __future__ import annotations

import numpy as np
from swarm_core.pose_sets import PoseCollector


def _as_bytes(pose_set) -> tuple:
    return (pose_set.stamp_ns, pose_set.newly_absent,
            *((a.dtype.str, a.shape, a.tobytes())
              for a in (pose_set.present, pose_set.rows, pose_set.stale)))


def test_full_frames_close_as_pose_by_pose_with_the_same_arrays():
    rng = np.random.default_rng(1000)
    n = 1000
    fast = PoseCollector(n, timeout=0.5)
    slow = PoseCollector(n, timeout=0.5)
    slow._fast = False
    for k in range(1, 8):
        # Every robot, then a frame without some (they become absent), then all again.
        robots = np.arange(n) if k != 3 else np.sort(rng.choice(n, n - 7, replace=False))
        rows = rng.normal(size=(robots.size, 6))
        got_fates, got = fast.offer_frame(robots, k * 100, rows, 0.1 * k)
        want_fates, want = slow.offer_frame(robots, k * 100, rows, 0.1 * k)
        assert got_fates == want_fates
        assert [_as_bytes(s) for s in got] == [_as_bytes(s) for s in want], k
        assert fast.absent == slow.absent and fast.last_closed == slow.last_closed
        for pose_set in got:
            # The set owns its arrays: the caller's frame may be reused.
            assert not np.shares_memory(pose_set.rows, rows)
            assert not np.shares_memory(pose_set.present, robots)

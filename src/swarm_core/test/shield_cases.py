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

"""Shared cases and independent checks of the shield tests (test_shield*.py).

The sub-stepping check cuts the period into many sub-steps (sub-arcs of `step` for the
exact integrator, points of the straight segment for Euler), so that every claim of the
shield is measured independently of its closed forms.
"""

from __future__ import annotations

import numpy as np
from swarm_core.dynamics import step
from swarm_core.initial import random_poses
from swarm_core.metrics import min_pair_distance
from swarm_core.params import SwarmParams

P = SwarmParams()
R = P.r
D_SAFE = P.d_safe
STEP = abs(P.v_t1) * P.T  # distance a mover covers in one period, 0.102 r
#: Slack of the independent check [m]: the shield allows 1e-12 per period.
SLACK = 1e-9
#: Mode-1 wheel speeds covering both signs of v_t1 and omega1, a tight turn and omega1 = 0.
WHEELS = ((-0.2, -0.14), (0.2, 0.14), (0.14, 0.2), (-0.14, -0.2), (0.2, -0.1), (-0.2, -0.2))


def make_params(integrator='exact', T=P.T, wheels=(P.v_r1, P.v_l1)):
    return P.replace(integrator=integrator, T=T, v_r1=wheels[0], v_l1=wheels[1])


def heading_for(direction, params=P):
    """Return the heading whose mode-1 chord over one period points along `direction`."""
    turn = 0.0 if params.integrator == 'euler' else 0.5 * params.omega1 * params.T
    return direction - turn + (np.pi if params.v_t1 < 0.0 else 0.0)


def substeps(poses, sigma, params, k=50):
    """Return the poses at times 0, T / k, ..., T of the period: (k + 1,) + poses.shape."""
    poses = np.asarray(poses, dtype=np.float64)
    out = [poses]
    if params.integrator == 'euler':
        end = step(poses, sigma, params)
        out += [poses + (end - poses) * (m / k) for m in range(1, k + 1)]
    else:
        out += [step(poses, sigma, params.replace(T=params.T * m / k))
                for m in range(1, k + 1)]
    return np.stack(out)


def swept_pairs(poses, sigma, params, k=50):
    """Return, per pair (i < j) of one run, the least distance over the sub-steps and d0."""
    path = substeps(poses, sigma, params, k)[..., :2]
    i, j = np.triu_indices(poses.shape[0], 1)
    d = np.hypot(path[:, i, 0] - path[:, j, 0], path[:, i, 1] - path[:, j, 1])
    return d.min(axis=0), d[0]


def worst_distance(poses, sigma, params, k=50):
    """Return the smallest pair distance over the sub-steps (per run for a batch)."""
    path = substeps(poses, sigma, params, k)
    if path.ndim == 3:
        return float(min_pair_distance(path).min())
    return np.stack([min_pair_distance(path[:, b]) for b in range(path.shape[1])]).min(1)


def dense_poses(n, seed, params=P, spacing=D_SAFE, fill=0.3):
    """Draw poses at `spacing` in a square holding `fill` of the hexagonal density."""
    side = np.sqrt(n * np.sqrt(3.0) / 2.0 / fill) * spacing
    return random_poses(n, seed=seed, width=side, height=side, min_spacing=spacing,
                        params=params)


def hexagon(rings, spacing, seed):
    """Build a hexagonal cluster of 1 + 3 rings (rings + 1) robots, random headings."""
    rng = np.random.default_rng(seed)
    pts = [(a, b) for a in range(-rings, rings + 1) for b in range(-rings, rings + 1)
           if abs(a + b) <= rings]
    xy = np.array([(a + 0.5 * b, np.sqrt(3.0) / 2.0 * b) for a, b in pts]) * spacing
    return np.column_stack([xy, rng.uniform(-np.pi, np.pi, len(xy))])


def squeezed(rng, params=P):
    """Put a robot between two neighbours on a line just outside d_min, heading along it."""
    line = rng.uniform(-np.pi, np.pi)
    u = np.array([np.cos(line), np.sin(line)])
    near, far = np.sort(rng.uniform(D_SAFE + 1e-6, 2.19 * R, 2))
    side = rng.choice([-1.0, 1.0])
    poses = np.array([[0.0, 0.0, heading_for(line + rng.normal(0.0, 0.05), params)],
                      [*(side * near * u), rng.uniform(-np.pi, np.pi)],
                      [*(-side * far * u), rng.uniform(-np.pi, np.pi)]])
    if rng.random() < 0.5:
        poses[0, 2] += np.pi
    return poses


def check_invariant(poses, result, params, safety=D_SAFE, k=50):
    """Assert that pairs `safety` apart at the start stay so at every sub-step."""
    lowest, start = swept_pairs(poses, result.sigma, params, k)
    assert (start >= safety).all()
    assert lowest.min() >= safety - SLACK, (lowest.min(), poses.tolist())


def positions_at(start, moving, tau, params):
    """Return the (K, M, 2) centres at times tau (K,) of robots starting at start (M, 3)."""
    v, w = params.v_t1, params.omega1
    th = start[None, :, 2]
    t = tau[:, None]
    if params.integrator == 'euler':
        chord, mid = v * t, th + 0.0 * t
    else:
        chord, mid = v * t * np.sinc(w * t / (2.0 * np.pi)), th + 0.5 * w * t
    chord = np.where(moving[None, :], chord, 0.0)
    return start[None, :, :2] + np.stack([chord * np.cos(mid), chord * np.sin(mid)], -1)

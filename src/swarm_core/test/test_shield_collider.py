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


"""The offset collider: discs ahead of the axles stay apart and inside, checked by sub-steps.

As in test_shield.py, the shield's claims are checked apart from its closed forms: the
period is cut into sub-steps (sub-arcs of `step` for the exact integrator, points of the
straight segment for Euler, the heading turning evenly) and every pair of collision
discs is measured at every sub-step.
"""

from __future__ import annotations

import numpy as np
import pytest
from swarm_core.dynamics import step
from swarm_core.initial import random_poses
from swarm_core.params import SwarmClfError, SwarmParams
from swarm_core.shield import Bounds, collider_centres, OffsetCollider, shield
from swarm_core.strategies import decide

#: The Robotarium V2 GRITSbot: a 0.135 m disc 0.025 m ahead of the axle, kept 0.15 apart.
DISC = OffsetCollider(offset=0.025, diameter=0.135, clearance=0.15)
#: A GRITSbot-like model (V2's wheel base, wheel speeds within its limit).
P = SwarmParams(d_iw=0.11, v_r0=-0.19, v_l0=0.19, v_r1=-0.19, v_l1=-0.133)
SLACK = 1e-9
BOX = Bounds(-0.6, 0.6, -0.5, 0.5, 0.055)
BIG = Bounds(-0.8, 0.8, -0.6, 0.6, 0.055)


def _substeps(poses, sigma, params, k=40):
    """Return the poses at times 0, T / k, ..., T: (k + 1,) + poses.shape."""
    out = [poses]
    if params.integrator == 'euler':
        end = step(poses, sigma, params)
        turn = np.where(sigma, params.omega1, params.omega0) * params.T
        for m in range(1, k + 1):
            frac = m / k
            out.append(np.column_stack([poses[:, :2] + (end[:, :2] - poses[:, :2]) * frac,
                                        poses[:, 2] + turn * frac]))
    else:
        out += [step(poses, sigma, params.replace(T=params.T * m / k))
                for m in range(1, k + 1)]
    return np.stack(out)


def _disc_gaps(path, collider=DISC):
    """Smallest distance between two colliders at each sub-step, and each pair's start."""
    c = collider_centres(path, collider)
    i, j = np.triu_indices(path.shape[1], 1)
    d = np.hypot(c[:, i, 0] - c[:, j, 0], c[:, i, 1] - c[:, j, 1])
    return d, d[0]


def test_the_collider_sits_ahead_of_the_axle_and_sets_the_axle_distance():
    poses = np.array([[0.1, -0.2, 0.0], [0.0, 0.0, 0.5 * np.pi], [1.0, 1.0, np.pi]])
    np.testing.assert_allclose(collider_centres(poses, DISC),
                               [[0.125, -0.2], [0.0, 0.025], [0.975, 1.0]], atol=1e-15)
    assert DISC.axle_distance == pytest.approx(0.2)
    assert OffsetCollider(0.025, 0.135).keep == 0.135
    for bad in (OffsetCollider(-0.01, 0.1), OffsetCollider(0.0, 0.0),
                OffsetCollider(0.01, 0.1, 0.05)):
        with pytest.raises(SwarmClfError):
            bad.validated()


@pytest.mark.parametrize('integrator', ['exact', 'euler'])
def test_shielded_discs_stay_apart_and_inside_over_every_period(integrator):
    """Random dense swarms, random wanted strings: every disc pair keeps the clearance."""
    params = P.replace(integrator=integrator)
    rng = np.random.default_rng(5)
    xlo, xhi, ylo, yhi = BOX.inner
    demoted = 0
    for trial in range(60):
        n = int(rng.integers(2, 12))
        poses = random_poses(n, seed=300 + trial, width=1.1, height=0.9,
                             min_spacing=DISC.axle_distance, params=params)
        sigma = rng.random(n) < 0.8
        res = shield(poses, sigma, params, collider=DISC, bounds=BOX)
        demoted += int(res.demoted.sum())
        path = _substeps(poses, res.sigma, params)
        gaps, _start = _disc_gaps(path)
        assert gaps.min() >= DISC.keep - SLACK, (trial, gaps.min())
        c = collider_centres(path, DISC)
        inside = (c[..., 0] >= xlo - SLACK) & (c[..., 0] <= xhi + SLACK) \
            & (c[..., 1] >= ylo - SLACK) & (c[..., 1] <= yhi + SLACK)
        # A disc outside at the start may stay (the shield only stops it going further).
        assert (inside | ~inside[0]).all(), trial
    assert demoted > 0  # the check had work to do


def _aggregate(params, collider, steps=400):
    """Run the collision-avoidance law, shielded, from 8 robots; return the disc gaps.

    Returns:
        (closest disc gap over every sub-step, whether every disc stayed in BIG, movers).

    """
    poses = random_poses(8, seed=2, width=1.6, height=1.2, min_spacing=0.25, margin=0.09,
                         params=params)
    xlo, xhi, ylo, yhi = BIG.inner
    closest, inside, moved = np.inf, True, 0
    for _ in range(steps):
        law = decide('clf_ca', poses, params, shield=False).sigma
        sigma = shield(poses, law, params, collider=collider, bounds=BIG).sigma
        moved += int(sigma.sum())
        path = _substeps(poses, sigma, params, k=8)
        gaps, _start = _disc_gaps(path)
        closest = min(closest, float(gaps.min()))
        c = collider_centres(path, DISC)
        inside &= bool((c[..., 0] >= xlo - SLACK).all() and (c[..., 0] <= xhi + SLACK).all()
                       and (c[..., 1] >= ylo - SLACK).all()
                       and (c[..., 1] <= yhi + SLACK).all())
        poses = path[-1]
    return closest, inside, moved


@pytest.mark.parametrize('integrator', ['exact', 'euler'])
def test_a_long_aggregation_keeps_the_discs_apart_at_every_substep(integrator):
    """The collision-avoidance law with the collider for 400 periods, 8 robots."""
    params = P.replace(integrator=integrator, d_safe=DISC.axle_distance)
    closest, inside, moved = _aggregate(params, DISC)
    assert closest >= DISC.keep - SLACK
    assert closest < DISC.keep + 0.02  # the swarm did close in on the shield
    assert inside and moved > 0


def test_the_axle_shield_alone_lets_the_discs_collide():
    """Without the collider (axles kept `clearance` apart), the same run collides."""
    params = P.replace(integrator='euler', d_safe=DISC.keep)
    closest, _inside, moved = _aggregate(params, None)
    assert moved > 0 and closest < DISC.diameter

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

"""The Robotarium submission, run as the testbed runs it: a plain script on rps, no ROS."""

from __future__ import annotations

import ast
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest
import swarm_core
from swarm_core.metrics import compute_metrics, kappa
from swarm_core.params import SwarmClfError
from swarm_core.shield import collider_centres
from swarm_core.strategies import decide
from swarm_robotarium.profiles import (GRITSBOT_COLLIDER, MAX_WHEEL_VELOCITY, profile_params,
                                       v2_wheel_speeds)
from swarm_robotarium.rps_plant import ARENA
from swarm_robotarium.submission import (core_modules, main, MAIN_SCRIPT, start_spacing,
                                         submission_params, submission_poses,
                                         write_submission)

P = submission_params()
#: The axles keep r + the collider's offset inside the arena.
BOUNDS = ARENA._replace(margin=P.r + GRITSBOT_COLLIDER.offset)


@pytest.fixture(scope='module')
def submission(tmp_path_factory):
    """Write the default submission, seed 1 and 40 s, then run it in a process of its own."""
    out = tmp_path_factory.mktemp('submission')
    assert main(['--out', str(out), '--no-figure']) == 0
    # -I: neither PYTHONPATH nor the user's site, so swarm_core can only come from the
    # folder; rps, numpy and scipy come from the interpreter's own site-packages.
    run = subprocess.run([sys.executable, '-I', MAIN_SCRIPT, '--record', 'run.npz'],
                         cwd=out, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    return out, run.stdout, np.load(out / 'run.npz')


def test_rps_reports_no_error_and_the_swarm_aggregates(submission):
    _out, stdout, record = submission
    assert 'No errors in your simulation!' in stdout
    assert 'Simulation had' not in stdout
    poses, modes = record['poses'], record['modes']
    assert poses.shape == (1213, 6, 3) and modes.shape == (1212, 6)
    assert kappa(poses[-1], P.r) == 1.0
    assert compute_metrics(poses, P).collisions.max() == 0
    # V2's collision check: the discs 0.025 m ahead of the axles, at every step, keep the
    # guide's 0.15 m (V2 flags 0.135).
    discs = collider_centres(poses, GRITSBOT_COLLIDER)
    i, j = np.triu_indices(6, 1)
    gaps = np.hypot(discs[:, i, 0] - discs[:, j, 0], discs[:, i, 1] - discs[:, j, 1])
    assert gaps.min() >= GRITSBOT_COLLIDER.keep - 1e-9
    xlo, xhi, ylo, yhi = ARENA._replace(margin=P.r).inner
    assert (discs[..., 0] >= xlo).all() and (discs[..., 0] <= xhi).all()
    assert (discs[..., 1] >= ylo).all() and (discs[..., 1] <= yhi).all()


def test_every_command_sent_is_within_v2s_wheel_limit(submission):
    """The commands the script sends, through V2's conversion, within 12.5 rad/s."""
    _out, _stdout, record = submission
    modes = record['modes']
    v = np.where(modes, P.v_t1, P.v_t0)
    omega = np.where(modes, P.omega1, P.omega0)
    left, right = v2_wheel_speeds(v, omega)
    assert max(np.abs(left).max(), np.abs(right).max()) <= MAX_WHEEL_VELOCITY
    # Table 1 (d_iw 0.105 m) would not be: mode 0 asks 13.1 rad/s of V2's wheels.
    table1 = profile_params('table1')
    assert max(abs(w) for w in v2_wheel_speeds(table1.v_t0, table1.omega0)) > 13.0


def test_its_bits_are_the_cores_on_the_same_poses(submission):
    _out, _stdout, record = submission
    bounds = BOUNDS
    poses, modes = record['poses'], record['modes']
    for k in range(modes.shape[0]):
        np.testing.assert_array_equal(
            modes[k], decide('clf_ca', poses[k], P, bounds=bounds).sigma, err_msg=str(k))
    assert modes.any() and (~modes).any()


def test_the_folder_is_flat_and_holds_the_core_modules_unchanged(submission):
    out, _stdout, _record = submission
    files = sorted(p.name for p in out.iterdir() if p.suffix == '.py')
    modules = core_modules()
    assert files == sorted([MAIN_SCRIPT, 'swarm_core___init__.py']
                           + [f'swarm_core_{m}.py' for m in modules])
    assert all(p.is_file() for p in out.iterdir())
    source = Path(swarm_core.__file__).resolve().parent
    for name in ['__init__', *modules]:
        assert (out / f'swarm_core_{name}.py').read_bytes() == \
            (source / f'{name}.py').read_bytes()
    # No ROS anywhere, and every swarm_core module a copied one imports is copied too
    # (if swarm_core has it: the run above shows that nothing missing was needed).
    ros = {'rclpy', 'rcl_interfaces', 'builtin_interfaces', 'rosgraph_msgs', 'swarm_ros',
           'swarm_interfaces', 'ament_index_python', 'rosbags', 'mcap'}
    for path in out.glob('*.py'):
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([node.module] if isinstance(node, ast.ImportFrom) and node.module
                     else [a.name for a in node.names] if isinstance(node, ast.Import) else [])
            for name in names:
                root = name.split('.')[0]
                assert root not in ros and not root.endswith('_msgs'), (path.name, name)
                module = name.split('.')[1] if root == 'swarm_core' and '.' in name else None
                if module is not None and (source / f'{module}.py').exists():
                    assert module in modules, (path.name, name)


def test_bad_submissions_are_refused(tmp_path):
    good = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]])
    with pytest.raises(SwarmClfError, match='outside the arena'):
        write_submission(tmp_path / 'a', np.array([[1.58, 0.0, 0.0], [0.0, 0.0, 0.0]]))
    with pytest.raises(SwarmClfError, match='closer than d_safe'):
        write_submission(tmp_path / 'b', np.array([[0.0, 0.0, 0.0], [0.29, 0.0, 0.0]]))
    with pytest.raises(SwarmClfError, match='N <= 20'):
        write_submission(tmp_path / 'f', submission_poses(21, seed=1))
    write_submission(tmp_path / 'g', submission_poses(20, seed=1))
    with pytest.raises(SwarmClfError, match='wheel speeds'):
        write_submission(tmp_path / 'h', good, params=P.replace(v_r0=-0.21, v_l0=0.21))
    with pytest.raises(SwarmClfError, match='BASE_LENGTH'):
        write_submission(tmp_path / 'i', good, params=profile_params('table1'))
    with pytest.raises(SwarmClfError, match='axle distance'):
        write_submission(tmp_path / 'j', good, params=P.replace(d_safe=0.15))
    assert start_spacing(P) == pytest.approx(0.3)
    with pytest.raises(SwarmClfError, match='duration'):
        write_submission(tmp_path / 'c', good, duration=0.0)
    write_submission(tmp_path / 'd', good)
    with pytest.raises(SwarmClfError, match='not empty'):
        write_submission(tmp_path / 'd', good)
    assert write_submission(tmp_path / 'd', good, overwrite=True)[0].name == MAIN_SCRIPT
    assert main(['--out', str(tmp_path / 'e'), '--initial-poses', '0,0,0,0.05,0,0']) == 2


def test_the_script_targets_v2_and_finds_the_api_at_run_time(tmp_path):
    """BOUNDARIES and debug() where they are, the figure on by default."""
    text = write_submission(tmp_path / 's', submission_poses(6, seed=3))[0].read_text()
    assert 'SHOW_FIGURE = True' in text
    for needed in ("hasattr(r, 'BOUNDARIES')", 'r.boundaries', "getattr(r, 'debug', None)",
                   "'call_at_scripts_end'", "constant(r, 'BASE_LENGTH')"):
        assert needed in text, needed
    assert 'SHOW_FIGURE = False' in write_submission(
        tmp_path / 't', submission_poses(6, seed=3), show_figure=False)[0].read_text()

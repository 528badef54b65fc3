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

"""The in-process runs of `make physics`: the motion capture, a run, the scripts' store."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
import sys
from types import ModuleType

import numpy as np
import pytest
from swarm_core.geometry import transmit_poses
from swarm_core.initial import random_poses
from swarm_core.params import SwarmParams
from swarm_core.rollout import rollout
from swarm_mujoco.mocap import Mocap, NOISE_STREAM
from swarm_mujoco.runs import physics_run, simulate

P = SwarmParams()
SCRIPTS = Path(__file__).resolve().parents[3] / 'scripts'


def script(name: str) -> ModuleType:
    """Import scripts/<name>.py as a module."""
    spec = importlib.util.spec_from_file_location(f'_h1_{name}', SCRIPTS / f'{name}.py')
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize('latency, noise_xy, noise_theta', [
    (0, 0.0, 0.0), (2, 0.0, 0.0), (0, 0.002, 0.01), (3, 0.002, 0.0)])
def test_the_mocap_is_mujoco_plants_documented_measurement(latency, noise_xy, noise_theta):
    # mujoco_plant's measurement as its docstring states it (the node itself now holds a
    # Mocap, so this is the independent check): step 0 exact; at step k >= 1 the true
    # poses of step max(k - latency, 0), plus uniform noise from the seed's stream 1,
    # one (N, 3) draw per step, only when a bound is > 0.
    n, steps, seed = 4, 12, 7
    true = np.random.default_rng(0).normal(size=(steps + 1, n, 3))
    mocap = Mocap(latency, noise_xy, noise_theta, seed)
    got = [mocap.start(true[0])] + [mocap.measure(true[k]) for k in range(1, steps + 1)]
    draws = np.random.default_rng([seed, NOISE_STREAM])
    bound = np.array([noise_xy, noise_xy, noise_theta])
    np.testing.assert_array_equal(got[0], true[0])
    for k in range(1, steps + 1):
        want = true[max(k - latency, 0)]
        if noise_xy > 0.0 or noise_theta > 0.0:
            want = want + draws.uniform(-1.0, 1.0, (n, 3)) * bound
        np.testing.assert_array_equal(got[k], want)
    if latency:
        assert not np.array_equal(got[latency + 1], true[latency + 1])


def test_the_kinematic_plant_is_the_cores_rollout_bit_for_bit():
    run = simulate(5, 3, 'clf_ca', 'ideal', duration=3.0, plant='kinematic')
    start = random_poses(5, seed=3, width=3.2, height=2.0, params=P)
    ref = rollout(start, P, 'clf_ca', run.poses.shape[0] - 1, observe=transmit_poses)
    np.testing.assert_array_equal(run.poses, ref.poses)
    assert run.record['steps'] == 92 and run.record['strategy'] == 'clf_ca'
    assert ref.modes.any() and not ref.modes.all()


def test_compensation_undoes_the_latency_of_a_plant_that_follows_the_model():
    exact = simulate(5, 2, 'clf_ca', 'ideal', duration=2.0, plant='kinematic', transmit=False)
    late = simulate(5, 2, 'clf_ca', 'ideal', latency=2, duration=2.0, plant='kinematic',
                    transmit=False)
    brought = simulate(5, 2, 'clf_ca', 'ideal', latency=2, duration=2.0, plant='kinematic',
                       transmit=False, compensate=True)
    np.testing.assert_array_equal(brought.poses, exact.poses)
    assert not np.array_equal(late.poses, exact.poses)
    assert brought.record['strategy'] == 'clf_ca+comp'


def test_a_physics_run_is_deterministic_and_counts_contacts():
    a = physics_run(4, 1, 'clf_ca', 'robust', latency=1, noise_xy=0.002, duration=1.5)
    b = physics_run(4, 1, 'clf_ca', 'robust', latency=1, noise_xy=0.002, duration=1.5)
    a.pop('wall_s'), b.pop('wall_s')
    assert a == b
    assert a['plant'] == 'mujoco' and a['contacts'] == 0 and a['strategy'] == 'clf_ca_robust'
    assert a['shield_margin'] > 0.01 and a['noise_theta'] == pytest.approx(0.01)
    kinematic = physics_run(4, 1, 'clf_ca', 'robust', latency=1, noise_xy=0.002,
                            duration=1.5, plant='kinematic')
    assert kinematic['contacts'] is None and kinematic['delta'] != a['delta']


def test_physics_safety_prints_its_json_line(capsys):
    assert script('physics_safety').main(['--num-robots', '4', '--runs', '2', '--duration',
                                          '0.5', '--shield', 'ideal']) == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out.strip().splitlines()[-1])
    assert {'runs', 'runs_with_contact', 'min_distance_over_r', 'mean_delta_tilde',
            'mean_eta', 'time_to_kappa1'} <= set(out)
    assert out['runs'] == 2 and out['runs_with_contact'] == 0
    assert '2/2 runs' in captured.err


def test_the_store_resumes_and_skips_a_truncated_line(tmp_path, monkeypatch, capsys):
    physics = script('physics')
    args = ['--cells', 'n6_clf_ca_*lat1_noise2mm', '--runs', '2', '--duration', '0.5',
            '--store', str(tmp_path / 'runs'), '--out', str(tmp_path),
            '--mismatch-periods', '5']
    assert physics.main(args + ['--workers', '1']) == 0  # through the process pool
    files = sorted((tmp_path / 'runs').glob('*.jsonl'))
    assert [f.name for f in files] == [
        'n6_clf_ca_kinematic_lat1_noise2mm.jsonl', 'n6_clf_ca_mujoco_lat1_noise2mm.jsonl',
        'n6_clf_ca_robust+comp_kinematic_lat1_noise2mm.jsonl',
        'n6_clf_ca_robust+comp_mujoco_lat1_noise2mm.jsonl']
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert summary['status'] == '4 cells of 4 complete (8 of 8 runs)'
    robust = next(g for g in summary['groups'] if g['cell'] == files[3].stem)
    assert robust['plant'] == 'mujoco' and robust['runs_with_contact'] == 0
    assert robust['runs'] == 2 and robust['complete']
    assert robust['strategy'] == 'clf_ca_robust+comp'
    assert (tmp_path / 'physics.md').exists() and (tmp_path / 'physics.png').exists()
    calls = []
    real = physics.task
    monkeypatch.setattr(physics, 'task',
                        lambda cell, seed, d: calls.append((cell.name, seed)) or real(cell,
                                                                                      seed, d))
    target = files[1]
    lines = target.read_text().splitlines(keepends=True)
    kept, dropped = lines[0], json.loads(lines[1])
    target.write_text(kept)
    assert physics.main(args + ['--workers', '0', '--no-report']) == 0
    assert calls == [(target.stem, dropped['seed'])]
    rerun = json.loads(target.read_text().splitlines()[1])
    rerun.pop('wall_s'), dropped.pop('wall_s')
    assert rerun == dropped  # deterministic
    # A run cut mid-line: the report warns and does not count it; a rerun redoes it.
    text = target.read_text()
    target.write_text(text[:-40])
    capsys.readouterr()
    assert physics.main(args + ['--report-only']) == 0
    assert 'truncated last line' in capsys.readouterr().err
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert summary['status'] == '3 cells of 4 complete (7 of 8 runs)'
    assert any('truncated' in w for w in summary['errors'])
    calls.clear()
    assert physics.main(args + ['--workers', '0', '--no-report']) == 0
    assert calls == [(target.stem, rerun['seed'])]
    assert [json.loads(line)['seed'] for line in target.read_text().splitlines()] == [
        json.loads(kept)['seed'], rerun['seed']]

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

"""The experiment runner: parallel runs through the graph, isolated, one bag each."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
import multiprocessing
import os

import numpy as np
import pytest
from swarm_analysis.run_data import read_run
from swarm_bringup import experiment
from swarm_bringup.experiment import main, run_experiment
from swarm_core.geometry import transmit_poses
from swarm_core.initial import random_poses
from swarm_core.params import SwarmClfError, SwarmParams
from swarm_core.profiles import MODEL_FIELDS, PROFILE_NAMES, profile_params, profile_values
from swarm_core.rollout import rollout
from swarm_ros.domains import is_held, LOCK_DIR

DURATION = 3.0
STEPS = int(round(DURATION / 0.033))


def _worker_domain(barrier) -> tuple[int, str]:
    """Run in a worker: wait until the other worker runs too; return pid and domain."""
    barrier.wait()
    return os.getpid(), os.environ['ROS_DOMAIN_ID']


def test_each_worker_holds_a_domain_of_its_own_while_it_lives():
    ctx = multiprocessing.get_context('spawn')
    with ctx.Manager() as manager:
        # Both tasks wait for each other, so they run in the two workers at once.
        barrier = manager.Barrier(2, timeout=120)
        with ProcessPoolExecutor(max_workers=2, mp_context=ctx,
                                 initializer=experiment._init_worker) as pool:
            futures = [pool.submit(_worker_domain, barrier) for _ in range(2)]
            got = dict(f.result(timeout=180) for f in futures)
            ids = sorted(int(d) for d in got.values())
            assert len(got) == 2 and len(set(ids)) == 2
            assert os.environ['ROS_DOMAIN_ID'] not in got.values()
            assert all(is_held(i) for i in ids)
    # The workers have exited: their locks are gone (the id may be someone else's now).
    for pid, domain in got.items():
        path = LOCK_DIR / f'{domain}.lock'
        assert not is_held(int(domain)) or path.read_text().strip() != str(pid)


def test_parallel_runs_are_isolated_and_each_is_its_seeds_trajectory(tmp_path):
    paths = run_experiment(name='exp', runs=4, strategy='sa', duration=DURATION, seed=5,
                           bag_dir=str(tmp_path), workers=2, progress=False)
    assert [p.rsplit('/', 1)[1] for p in paths] == ['run_0', 'run_1', 'run_2', 'run_3']
    params = SwarmParams()
    for k, path in enumerate(paths):
        run = read_run(path)
        assert run.complete and run.seed == 5 + k
        core = rollout(random_poses(6, seed=5 + k, params=params), params, 'sa', STEPS,
                       observe=transmit_poses)
        # Two workers ran at once: had their topics mixed, the bits would differ.
        assert np.array_equal(run.switching.modes[:STEPS], core.modes)


def test_existing_experiment_is_not_overwritten_by_accident(tmp_path, capsys):
    (tmp_path / 'exp').mkdir()
    with pytest.raises(SwarmClfError, match='already exists'):
        run_experiment(name='exp', runs=1, bag_dir=str(tmp_path), progress=False)
    code = main(['--name', 'exp', '--runs', '1', '--bag-dir', str(tmp_path)])
    assert code == 2
    assert 'already exists' in capsys.readouterr().err


def test_bad_options_name_what_is_wrong(tmp_path):
    with pytest.raises(SwarmClfError, match='runs=0'):
        run_experiment(name='x', runs=0, bag_dir=str(tmp_path), progress=False)
    with pytest.raises(SwarmClfError, match="strategy='bogus'"):
        run_experiment(name='x', runs=1, strategy='bogus', bag_dir=str(tmp_path),
                       progress=False)
    with pytest.raises(SystemExit):
        main(['--name', 'x', '--arena', '3.2by2'])


def test_the_profile_option_runs_the_graph_on_that_robot_model(tmp_path, capsys):
    code = main(['--name', 'grits', '--runs', '1', '--duration', '1.0', '--seed', '2',
                 '--profile', 'gritsbot', '--workers', '1', '--bag-dir', str(tmp_path),
                 '--no-analysis'])
    assert code == 0, capsys.readouterr().err
    run = read_run(tmp_path / 'grits' / 'run_0')
    recorded = run.run_info['parameters']
    # What the nodes ran on: the profile's model (d_iw 0.11, not Table 1's 0.105).
    assert {f: recorded[f] for f in MODEL_FIELDS} == profile_values('gritsbot')
    assert recorded['d_iw'] != profile_values('table1')['d_iw']
    params = profile_params('gritsbot')
    steps = int(round(1.0 / params.T))
    core = rollout(random_poses(6, seed=2, params=params), params, 'clf_ca', steps,
                   observe=transmit_poses)
    assert np.array_equal(run.switching.modes[:steps], core.modes)


def test_the_profile_option_takes_the_profiles_names_only():
    parser = experiment.build_parser()
    assert parser.parse_args(['--name', 'x']).profile == PROFILE_NAMES[0] == 'table1'
    for name in PROFILE_NAMES:
        assert parser.parse_args(['--name', 'x', '--profile', name]).profile == name
    with pytest.raises(SystemExit):
        parser.parse_args(['--name', 'x', '--profile', 'khepera'])

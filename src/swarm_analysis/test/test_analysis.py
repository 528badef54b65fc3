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

"""Tests of analysis and summary: time series, the metrics recompute, run and group summaries."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
from swarm_analysis import analysis
from swarm_analysis.run_data import read_run
from swarm_analysis.summary import (find_bags, group_fields, load_runs, run_fields,
                                    STAT_FIELDS, summarize, summarize_run, SUMMARY_SCHEMA,
                                    summary_table, write_runs_csv, write_summary_csv,
                                    write_summary_json, write_timeseries_csv)
from swarm_analysis.synthetic import T_NS, write_run
from swarm_core.metrics import compute_metrics
from swarm_core.params import SwarmParams


def _strict_json(text):
    def refuse(name):
        raise ValueError(f'non-standard JSON constant {name}')
    return json.loads(text, parse_constant=refuse)


def test_recorded_metrics_match_their_recompute(tmp_path):
    for strategy in ('clf_ca', 'clf', 'sa'):
        run = write_run(tmp_path / strategy, n=5, steps=15, strategy=strategy, seed=3)
        check = analysis.check_metrics(read_run(run.path))
        assert check.skipped is None
        assert check.compared == 15 and check.unmatched == 0
        assert check.mismatches == (), check.describe()
        assert check.ok
        # V and V-dot too: the recorder copies them from the decision (NaN for sa).
        assert check.fields == analysis.CHECK_FIELDS and 'v_dot' in check.fields


@pytest.mark.parametrize('field', ['delta', 'kappa', 'v_dot', 'collisions'])
def test_a_corrupted_recorded_value_is_reported(tmp_path, field):
    factor = 3 if field == 'collisions' else 1.0 + 1e-6
    # the cluster poses have one overlapping pair at step 6
    run = write_run(tmp_path / 'run', n=3, seed=1, poses=_cluster_poses(),
                    tamper=(6, field, factor))
    data = read_run(run.path)
    assert getattr(data.metrics, field)[6] != run.metrics[field][6]  # really tampered
    check = analysis.check_metrics(data)
    assert not check.ok
    assert len(check.mismatches) == 1
    bad = check.mismatches[0]
    assert bad.field == field and bad.stamp_ns == 6 * T_NS
    assert bad.recomputed == pytest.approx(run.metrics[field][6], rel=1e-12)
    assert bad.recorded == pytest.approx(run.metrics[field][6] * factor, rel=1e-12)
    assert field in check.describe() and 't=0.198 s' in check.describe()
    summary = summarize_run(data)
    assert summary.metrics_mismatches == 1
    assert any('differ from the recompute' in w for w in summary.warnings)


def test_a_difference_within_the_tolerance_is_not_reported(tmp_path):
    run = write_run(tmp_path / 'run', n=4, steps=6, seed=2, tamper=(3, 'delta', 1 + 1e-12))
    data = read_run(run.path)
    assert data.metrics.delta[3] != run.metrics['delta'][3]  # really tampered
    assert analysis.check_metrics(data).ok
    assert not analysis.check_metrics(data, rtol=1e-14, atol=0.0).ok


def test_check_is_skipped_without_metrics_and_series_are_recomputed(tmp_path):
    full = write_run(tmp_path / 'full', n=4, steps=12, seed=5)
    bare = write_run(tmp_path / 'bare', n=4, steps=12, seed=5, with_metrics=False)
    check = analysis.check_metrics(read_run(bare.path))
    assert check.skipped and 'no /swarm/metrics' in check.describe()
    recorded = analysis.time_series(read_run(full.path))
    recomputed = analysis.time_series(read_run(bare.path))
    assert recorded.source == 'recorded' and recomputed.source == 'recomputed'
    for name in ('kappa', 'delta', 'delta_tilde', 'eta', 'v', 'v_dot', 'min_distance'):
        np.testing.assert_allclose(getattr(recomputed, name), getattr(recorded, name),
                                   rtol=1e-9, err_msg=name)
    np.testing.assert_array_equal(recomputed.collisions, recorded.collisions)
    assert recomputed.delta_star == pytest.approx(recorded.delta_star)


def test_time_series_of_one_run(tmp_path):
    run = write_run(tmp_path / 'run', n=3, steps=9, seed=4)
    series = analysis.time_series(read_run(run.path))
    assert len(series) == 9 and series.name == 'run'
    np.testing.assert_allclose(series.t, np.arange(9) * T_NS * 1e-9)
    np.testing.assert_array_equal(series.delta, run.metrics['delta'])
    np.testing.assert_array_equal(series.v_dot, run.metrics['v_dot'])
    np.testing.assert_array_equal(series.sigma, run.modes)
    np.testing.assert_allclose(series.sigma_t, series.t)
    out = write_timeseries_csv(series, tmp_path / 'ts.csv')
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 9
    assert [r['sigma'] for r in rows] == [''.join('1' if b else '0' for b in m)
                                          for m in run.modes]
    assert float(rows[4]['delta']) == run.metrics['delta'][4]


def _cluster_poses():
    """3 robots: apart for 4 steps, then a tight cluster; 0 and 1 overlap at 6-7 and 9."""
    steps = 11
    poses = np.zeros((steps, 3, 3))
    for k in range(steps):
        if k < 4:
            poses[k, :, 0] = [0.0, 1.0, 2.0]
        else:
            poses[k, :, 0] = [0.0, 0.15, 0.30]  # adjacent (< 4 r), not overlapping
        if k in (6, 7, 9):
            poses[k, 1, 0] = 0.05  # closer than 2 r = 0.11 to robot 0
    return poses


def test_time_to_kappa1_and_collision_events(tmp_path):
    poses = _cluster_poses()
    run = write_run(tmp_path / 'run', n=3, seed=0, poses=poses)
    summary = summarize_run(read_run(run.path))
    assert summary.time_to_kappa1 == pytest.approx(4 * T_NS * 1e-9)
    assert summary.kappa == 1.0
    assert (summary.collisions, summary.collision_steps) == (2, 3)
    assert summary.min_distance == pytest.approx(0.05)
    assert summary.metrics_mismatches == 0 and summary.steps == 11
    assert summary.duration == pytest.approx(10 * T_NS * 1e-9)
    never = write_run(tmp_path / 'never', n=3, seed=0, poses=poses[:4])
    assert math.isnan(summarize_run(read_run(never.path)).time_to_kappa1)


def test_collision_events_for_large_swarms_agree_with_a_brute_force():
    rng = np.random.default_rng(7)
    n, k, r = 70, 6, 0.055
    poses = np.zeros((k, n, 3))
    poses[:, :, 0] = np.arange(n) * 0.5
    poses[:, :, 1] = rng.uniform(0, 0.01, size=(k, n))
    poses[1:3, 5, 0] = poses[1:3, 6, 0] - 0.05  # 5 and 6 overlap at steps 1-2
    poses[4, 40, 0] = poses[4, 41, 0] - 0.02    # 40 and 41 at step 4
    poses[5, 5, 0] = poses[5, 6, 0] - 0.05      # 5 and 6 again at step 5
    assert analysis.collision_events(poses, r) == (3, 4)
    assert analysis.collision_events(poses[:, :60], r) == (3, 4)  # the dense path


def test_run_params_come_from_the_run_description(tmp_path):
    custom = SwarmParams(r=0.06)
    info = {'num_robots': 3, 'strategy': 'clf_ca', 'parameters': custom.to_dict()}
    run = write_run(tmp_path / 'a', n=3, steps=2, use_core=False, run_info=info)
    params, warnings = analysis.run_params(read_run(run.path))
    assert params == custom and warnings == ()
    run = write_run(tmp_path / 'b', n=3, steps=2, use_core=False,
                    run_info={'num_robots': 3, 'params': {'r': -1.0}})
    params, warnings = analysis.run_params(read_run(run.path))
    # invalid recorded values: defaults, and say so (the simulator entry is not used)
    assert params == SwarmParams() and 'invalid' in warnings[0]


def _make_experiment(root):
    runs = [write_run(root / f'run_{i}', n=4, steps=8 + i, seed=i,
                      strategy='sa' if i == 2 else 'clf_ca') for i in (1, 2, 10)]
    (root / 'run_5').mkdir()  # empty: reported
    (root / 'figures').mkdir()
    (root / 'figures' / 'x.png').write_bytes(b'png')  # other files: skipped
    return runs


def test_find_bags_in_natural_order(tmp_path):
    _make_experiment(tmp_path)
    names = [p.name for p in find_bags(tmp_path)]
    assert names == ['run_1', 'run_2', 'run_5', 'run_10']
    assert find_bags(tmp_path / 'run_2') == [tmp_path / 'run_2']
    assert find_bags(tmp_path / 'figures') == [tmp_path / 'figures']


def test_summary_of_a_directory(tmp_path):
    runs = _make_experiment(tmp_path)
    loaded, errors = load_runs(tmp_path)
    assert [r.path.name for r in loaded] == ['run_1', 'run_2', 'run_10']
    assert len(errors) == 1 and 'run_5' in errors[0] and 'empty directory' in errors[0]
    summaries = [summarize_run(r) for r in loaded]
    summary = summarize(summaries, errors)
    assert [(g.strategy, g.num_robots, g.runs) for g in summary.groups] == \
        [('clf_ca', 4, 2), ('sa', 4, 1)]
    clf = summary.groups[0]
    finals = [runs[0].metrics['delta'][-1], runs[2].metrics['delta'][-1]]
    assert clf.stats['delta']['mean'] == pytest.approx(np.mean(finals))
    assert clf.stats['delta']['min'] == min(finals)
    assert clf.stats['delta']['max'] == max(finals)
    assert clf.stats['delta']['std'] == pytest.approx(np.std(finals))
    expected_eta = [runs[0].metrics['eta'][-1], runs[2].metrics['eta'][-1]]
    assert clf.stats['eta']['mean'] == pytest.approx(np.mean(expected_eta))

    out = write_summary_csv(summary, tmp_path / 'out' / 'summary.csv')
    with out.open() as f:
        reader = csv.DictReader(f)
        rows = list(reader)
        assert reader.fieldnames == group_fields()
    assert len(rows) == 2 and rows[0]['strategy'] == 'clf_ca'
    assert float(rows[0]['delta_mean']) == pytest.approx(np.mean(finals))
    assert rows[0]['runs'] == '2'
    for name in STAT_FIELDS:
        assert f'{name}_mean' in rows[0] and f'{name}_std' in rows[0]

    doc = _strict_json(write_summary_json(summary, tmp_path / 's.json').read_text())
    assert doc['schema'] == SUMMARY_SCHEMA
    assert set(doc) == {'schema', 'groups', 'runs', 'errors', 'refused'}
    group = doc['groups'][0]
    assert set(group['delta']) == {'mean', 'min', 'max', 'std'}
    assert group['delta']['mean'] == pytest.approx(np.mean(finals))
    assert {'runs_kappa1', 'collisions_total', 'runs_with_collision',
            'metrics_mismatches', 'incomplete_runs'} <= set(group)
    assert len(doc['runs']) == 3 and doc['errors'] == errors
    assert set(doc['runs'][0]) == set(run_fields())
    assert doc['runs'][1]['strategy'] == 'sa'

    out = write_runs_csv(summary, tmp_path / 'runs.csv')
    rows = list(csv.DictReader(out.open()))
    assert [r['name'] for r in rows] == ['run_1', 'run_2', 'run_10']
    assert float(rows[2]['delta']) == runs[2].metrics['delta'][-1]

    table = summary_table(summary)
    assert 'clf_ca, N = 4: 2 runs' in table and 'sa, N = 4: 1 runs' in table
    assert f'{np.mean(finals):.4g}' in table
    assert '1 bag(s) could not be read' in table


def test_nan_values_become_null_and_empty_in_outputs(tmp_path):
    run = write_run(tmp_path / 'r', n=3, steps=3, seed=0, poses=_cluster_poses()[:3])
    summary = summarize([summarize_run(read_run(run.path))])
    assert math.isnan(summary.runs[0].time_to_kappa1)
    doc = _strict_json(write_summary_json(summary, tmp_path / 's.json').read_text())
    assert doc['runs'][0]['time_to_kappa1'] is None
    assert doc['groups'][0]['time_to_kappa1']['mean'] is None
    row = next(csv.DictReader(write_runs_csv(summary, tmp_path / 'r.csv').open()))
    assert row['time_to_kappa1'] == ''


def test_cut_bag_is_summarised_as_incomplete(tmp_path):
    run = write_run(tmp_path / 'run', n=3, steps=80, seed=0, chunk_bytes=4096)
    mcap = run.path / 'run.mcap'
    with mcap.open('r+b') as f:
        f.truncate(mcap.stat().st_size * 2 // 3)
    (run.path / 'metadata.yaml').unlink()
    data = read_run(run.path)
    summary = summarize_run(data)
    assert not summary.complete and 0 < summary.steps < 80
    assert summary.metrics_mismatches == 0 and summary.metrics_checked > 0
    k = summary.steps
    assert summary.delta == run.metrics['delta'][k - 1]
    group = summarize([summary]).groups[0]
    assert group.incomplete_runs == 1


def test_core_metrics_agree_with_the_synthetic_recording(tmp_path):
    # guards the helper itself: what it records is the core's compute_metrics
    run = write_run(tmp_path / 'r', n=3, steps=4, seed=9)
    m = compute_metrics(run.poses[2], SwarmParams())
    assert run.metrics['delta'][2] == m.delta and run.metrics['kappa'][2] == m.kappa

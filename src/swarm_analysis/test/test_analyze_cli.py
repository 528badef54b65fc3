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

"""Tests of the swarm_analyze command: outputs, bad input, exit status."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from swarm_analysis.analyze_cli import main
from swarm_analysis.summary import SUMMARY_SCHEMA
from swarm_analysis.synthetic import shared_typestore, write_run


def _run(capsys, *argv):
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert 'Traceback' not in out + err
    return status, out, err


def _foreign(path):
    ts = shared_typestore()
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection('/chatter', 'std_msgs/msg/String', typestore=ts)
        w.write(conn, 1, ts.serialize_cdr(ts.types['std_msgs/msg/String'](data='x'),
                                          'std_msgs/msg/String'))


@pytest.fixture
def experiment(tmp_path):
    root = tmp_path / 'exp'
    runs = [write_run(root / f'run_{i}', n=3, steps=10 + i, seed=i) for i in range(1, 4)]
    return root, runs


def test_help(capsys):
    status, out, _ = _run(capsys, '--help')
    assert status == 0
    for option in ('BAG_OR_DIR', '--out', '--figures', '--csv', '--json', '--run-index',
                   '--accept-incomplete', 'exit status', '4\nwhen a bag is incomplete'):
        assert option in out


def test_usage_error_exits_2(capsys):
    status, _, err = _run(capsys, '--no-such-option', 'x')
    assert status == 2 and 'unrecognized arguments' in err


def test_directory_with_good_and_bad_bags(experiment, capsys):
    root, runs = experiment
    (root / 'run_4').mkdir()
    _foreign(root / 'run_5')
    out_dir = root.parent / 'analysis'
    status, out, err = _run(capsys, root, '--out', out_dir, '--figures')
    assert status == 0
    assert 'clf_ca, N = 3: 3 runs' in out and '2 bag(s) could not be read' in out
    errors = [line for line in err.splitlines() if ': error: ' in line]
    assert len(errors) == 2
    assert any('run_4' in e and 'empty directory' in e for e in errors)
    assert any('run_5' in e and 'not a swarm_clf bag' in e for e in errors)
    names = {p.name for p in out_dir.iterdir()}
    assert {'summary.csv', 'runs.csv', 'summary.json', 'timeseries_clf_ca_n3_run_2.csv',
            'fig3_final_configuration_clf_ca_n3.png', 'fig4_vdot_sigma_clf_ca_n3.png',
            'fig5_metrics_clf_ca_n3.png'} <= names
    for name in names:
        assert (out_dir / name).stat().st_size > 0
    doc = json.loads((out_dir / 'summary.json').read_text())
    assert doc['schema'] == SUMMARY_SCHEMA and len(doc['runs']) == 3
    assert len(doc['errors']) == 2
    rows = list(csv.DictReader((out_dir / 'runs.csv').open()))
    assert [r['name'] for r in rows] == ['run_1', 'run_2', 'run_3']
    assert float(rows[2]['delta']) == runs[2].metrics['delta'][-1]


def test_single_bag_and_explicit_outputs(experiment, tmp_path, capsys):
    root, runs = experiment
    status, out, err = _run(capsys, root / 'run_1', '--csv', tmp_path / 'a.csv',
                            '--json', tmp_path / 'a.json', '--timeseries', tmp_path / 't.csv')
    assert status == 0 and err == ''
    assert 'run run_1: 11 samples' in out and '0 mismatches' in out
    assert (tmp_path / 'a.csv').is_file() and (tmp_path / 'a.json').is_file()
    rows = list(csv.DictReader((tmp_path / 't.csv').open()))
    assert len(rows) == 11


def test_run_index_picks_the_chosen_run(experiment, tmp_path, capsys):
    root, _ = experiment
    status, _, err = _run(capsys, root, '--out', tmp_path / 'o', '--run-index', 3)
    assert status == 0 and (tmp_path / 'o' / 'timeseries_clf_ca_n3_run_3.csv').is_file()
    status, _, err = _run(capsys, root, '--out', tmp_path / 'p', '--run-index', 9)
    assert status == 0 and '--run-index 9 is outside 1..3' in err
    assert (tmp_path / 'p' / 'timeseries_clf_ca_n3_run_2.csv').is_file()


@pytest.mark.parametrize('make', ['missing', 'empty', 'foreign', 'junk'])
def test_nothing_readable_exits_1_with_one_line(tmp_path, capsys, make):
    path = tmp_path / make
    if make == 'empty':
        path.mkdir()
    elif make == 'foreign':
        _foreign(path)
    elif make == 'junk':
        path.mkdir()
        (path / 'junk.mcap').write_bytes(b'\x00' * 64)
    status, out, err = _run(capsys, path)
    assert status == 1 and out == ''
    lines = err.splitlines()
    assert len(lines) == 2
    assert lines[0].startswith('swarm_analyze: error: ') and str(path) in lines[0]
    assert lines[1] == f'swarm_analyze: error: nothing readable at {path}'


def test_damaged_bags_are_analysed_as_far_as_readable(tmp_path, capsys):
    cut = write_run(tmp_path / 'cut', n=3, steps=60, seed=1, chunk_bytes=4096).path
    mcap = cut / 'cut.mcap'
    with mcap.open('r+b') as f:
        f.truncate(mcap.stat().st_size // 2)
    (cut / 'metadata.yaml').unlink()
    status, out, err = _run(capsys, cut)
    assert status == 4  # an incomplete bag
    assert '(1 incomplete' in out and 'INCOMPLETE bag: cut.mcap is cut short' in out
    assert 'metadata.yaml is missing' in err and 'truncated' in err
    assert all(line.startswith('swarm_analyze: ') for line in err.splitlines())
    assert _run(capsys, cut, '--accept-incomplete')[0] == 0
    status, _, _ = _run(capsys, cut, '--strict')
    assert status == 4
    status, _, _ = _run(capsys, cut, '--strict', '--accept-incomplete')
    assert status == 3


def test_mismatches_are_reported_and_strict_fails(tmp_path, capsys):
    bag = write_run(tmp_path / 'bad', n=3, steps=8, seed=2, tamper=(5, 'delta', 1.01)).path
    status, out, err = _run(capsys, bag)
    assert status == 0 and '1 metric mismatches' in out
    assert 'differ from the recompute' in err and 'delta at t=0.165 s' in err
    status, _, _ = _run(capsys, bag, '--strict')
    assert status == 3
    status, out, err = _run(capsys, bag, '--no-check', '--strict')
    assert status == 0 and '0 metric mismatches' in out


def test_as_a_process(experiment, tmp_path):
    root, _ = experiment
    ok = subprocess.run([sys.executable, '-m', 'swarm_analysis.analyze_cli', str(root),
                         '--json', str(tmp_path / 's.json')], capture_output=True, text=True,
                        timeout=120)
    assert ok.returncode == 0 and 'clf_ca, N = 3' in ok.stdout
    bad = subprocess.run([sys.executable, '-m', 'swarm_analysis.analyze_cli',
                          str(tmp_path / 'missing')], capture_output=True, text=True,
                         timeout=120)
    assert bad.returncode == 1 and 'Traceback' not in bad.stderr
    assert 'does not exist' in bad.stderr

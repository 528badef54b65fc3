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


"""Committed files kept when only float rounding changed, rewritten on any other change."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest
from swarm_analysis.stable_files import ATOL, RTOL, same_values, write_stable

DOC = {'schema': 'swarm_clf.summary/1', 'runs': 100, 'seed': 7,
       'eta': {'mean': 18.492396038442646, 'std': 6.210267307276049, 'min': -0.0},
       'min_distance': 0.14706974380224286, 'v_dot': 1.3e-17, 'kappa': 1.0,
       'time_to_kappa1': None, 'tiny': 1e-05, 'big': 1.2345678901234567e+100,
       'path': 'core/clf_ca/seed_0', 'complete': True}


def dump(doc: dict) -> str:
    return json.dumps(doc, indent=2, allow_nan=False) + '\n'


def nudge(doc: dict, ulps: int) -> dict:
    """Return doc with every float moved by `ulps` units in the last place."""
    def move(x):
        if isinstance(x, dict):
            return {k: move(v) for k, v in x.items()}
        if isinstance(x, float):
            for _ in range(ulps):
                x = float(np.nextafter(x, np.inf))
        return x
    return move(doc)


def table(rows: list[list]) -> str:
    with io.StringIO(newline='') as f:
        csv.writer(f).writerows(rows)  # CR LF line ends, as the summaries' csv
        return f.getvalue()


def test_floats_rounded_differently_are_the_same_values():
    old = dump(DOC)
    new = dump(nudge(DOC, 4))
    assert new != old  # a CPU that rounds differently writes other digits
    assert same_values(old, new)
    assert same_values(old, old)
    rows = [['path', 'eta', 'collisions'], ['seed_0', 21.765858664388432, 0]]
    moved = [rows[0], ['seed_0', float(np.nextafter(21.765858664388432, 0)), 0]]
    assert table(moved) != table(rows) and same_values(table(rows), table(moved))


@pytest.mark.parametrize('change', [
    {'eta': {'mean': 18.492396038442646 * (1 + 1e-9), 'std': 6.210267307276049,
             'min': -0.0}},  # a float beyond the tolerance
    {'v_dot': 2e-12},  # near 0: beyond ATOL
    {'runs': 101}, {'seed': 8},  # integers exact
    {'kappa': 1},  # a float that became an integer
    {'time_to_kappa1': 12.5},  # null that became a number
    {'path': 'core/clf_ca/seed_1'}, {'complete': False}, {'schema': 'swarm_clf.summary/2'},
    {'extra': 0.0},  # a field more
])
def test_any_other_change_is_a_change(change):
    assert not same_values(dump(DOC), dump(dict(DOC, **change)))


def test_the_tolerance_is_relative_plus_absolute():
    assert same_values('x 1000000.0', f'x {1e6 * (1 + 0.5 * RTOL)!r}')
    assert not same_values('x 1000000.0', f'x {1e6 * (1 + 2 * RTOL)!r}')
    assert same_values('x 0.0', f'x {0.5 * ATOL!r}')
    assert not same_values('x 0.0', f'x {2 * ATOL!r}')
    assert not same_values('x 1.0', 'x 1.0 1.0') and not same_values('a 1.0', 'b 1.0')
    assert not same_values('x 1.0\r\n', 'x 1.0\n')  # bytes of the text count too


def test_write_stable_keeps_a_file_that_says_the_same(tmp_path):
    path = tmp_path / 'out' / 'summary.json'
    assert write_stable(path, dump(DOC))  # a new file is written (and its folder made)
    committed = path.read_bytes()
    assert not write_stable(path, dump(nudge(DOC, 2)))
    assert path.read_bytes() == committed
    changed = dump(dict(DOC, runs=99))
    assert write_stable(path, changed)
    assert path.read_bytes() == changed.encode()
    rows = table([['a', 0.1], ['b', 0.2]])
    assert write_stable(tmp_path / 'runs.csv', rows)
    assert (tmp_path / 'runs.csv').read_bytes() == rows.encode()  # CR LF kept
    assert not write_stable(tmp_path / 'runs.csv', table([['a', 0.1], ['b', 0.2]]))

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


"""The committed summaries of `make predictive`: rewritten on a change, not on rounding.

On a CPU that rounds its sums differently the runs come out in the 16th digit apart;
scripts/predictive.py then keeps docs/predictive as committed (stable_files.write_stable).
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json

from conftest import WORKSPACE
import numpy as np
import pytest
from swarm_analysis.summary import summarize, write_summary_json

COMMITTED = WORKSPACE / 'docs' / 'predictive'
FILES = ('summary.json', 'summary.csv', 'runs.csv')


@pytest.fixture(scope='module')
def predictive():
    """Import scripts/predictive.py as a module."""
    spec = importlib.util.spec_from_file_location('predictive',
                                                  WORKSPACE / 'scripts' / 'predictive.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def committed(tmp_path, predictive):
    """Return the folder of summaries written now from docs/predictive's runs, and the runs.

    Written here (not copied), so that the test holds whatever the summary schema of this
    tree: it is about the writer, not about the committed digits.
    """
    doc = json.loads((COMMITTED / 'summary.json').read_text())
    runs = [predictive.run_summary(r) for r in doc['runs']]
    predictive.write_summary(runs, tmp_path)
    return tmp_path, runs


def _nudged(run):
    """Return a run as another CPU gives it: every nonzero finite float one ulp up."""
    values = {}
    for field in dataclasses.fields(run):
        value = getattr(run, field.name)
        if isinstance(value, float) and np.isfinite(value) and value != 0.0:
            value = float(np.nextafter(value, np.inf))
        values[field.name] = value
    return dataclasses.replace(run, **values)


def test_runs_rounded_differently_leave_the_committed_files(committed, predictive):
    out, runs = committed
    before = {name: (out / name).read_bytes() for name in FILES}
    nudged = [_nudged(r) for r in runs]
    # Written plainly, the summary differs from the committed one (what the issue saw) ...
    plain = write_summary_json(summarize(nudged), out / 'plain.json').read_bytes()
    assert plain != before['summary.json']
    # ... and the script's writer keeps every committed file as it is.
    predictive.write_summary(nudged, out)
    assert {name: (out / name).read_bytes() for name in FILES} == before


def test_a_changed_run_rewrites_the_summaries(committed, predictive):
    out, runs = committed
    before = {name: (out / name).read_bytes() for name in FILES}
    changed = list(runs)
    changed[0] = dataclasses.replace(changed[0], eta=changed[0].eta + 1e-6)
    predictive.write_summary(changed, out)
    doc = json.loads((out / 'summary.json').read_text())
    assert doc['runs'][0]['eta'] == changed[0].eta
    for name in FILES:  # the run, and the group's mean and std
        assert (out / name).read_bytes() != before[name], name

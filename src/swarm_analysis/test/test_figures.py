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

"""Tests of figures: Fig. 3-5 are written as non-blank PNGs; the resampling is exact."""

from __future__ import annotations

import dataclasses

from matplotlib.image import imread
import numpy as np
import pytest
from swarm_analysis import analysis, figures
from swarm_analysis.run_data import read_run
from swarm_analysis.synthetic import T_NS, write_run

PNG_MAGIC = b'\x89PNG\r\n\x1a\n'


def _assert_png(path):
    assert path.is_file() and path.read_bytes()[:8] == PNG_MAGIC
    image = imread(path)
    assert image.shape[0] > 300 and image.shape[1] > 300
    assert image[..., :3].std() > 0.05  # not a blank canvas


@pytest.fixture(scope='module')
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp('figs')
    return [read_run(write_run(root / f'run_{i}', n=4, steps=10 + 2 * i, seed=i).path)
            for i in range(3)]


def test_default_run_index():
    assert figures.default_run_index(100) == 49  # the 50th test
    assert figures.default_run_index(3) == 1
    assert figures.default_run_index(2) == 0
    assert figures.default_run_index(1) == 0


def test_fig3_final_configuration(runs, tmp_path):
    out = figures.plot_final_configuration(runs[0], tmp_path / 'sub' / 'fig3.png')
    assert out == tmp_path / 'sub' / 'fig3.png'
    _assert_png(out)


def test_fig3_needs_a_pose_set(runs, tmp_path):
    empty = dataclasses.replace(runs[0], poses=np.zeros((0, 4, 3)),
                                pose_stamps_ns=np.zeros(0, np.int64))
    with pytest.raises(ValueError, match='no complete pose set'):
        figures.plot_final_configuration(empty, tmp_path / 'x.png')
    assert not (tmp_path / 'x.png').exists()


def test_fig4_vdot_and_sigma(runs, tmp_path):
    _assert_png(figures.plot_vdot_sigma(analysis.time_series(runs[1]), tmp_path / 'f4.png'))


def test_fig4_for_sa_without_vdot(tmp_path):
    run = read_run(write_run(tmp_path / 'sa', n=3, steps=6, strategy='sa').path)
    series = analysis.time_series(run)
    assert np.isnan(series.v_dot).all()
    _assert_png(figures.plot_vdot_sigma(series, tmp_path / 'f4.png'))


def test_fig5_metrics_over_runs(runs, tmp_path):
    series = [analysis.time_series(r) for r in runs]
    _assert_png(figures.plot_metrics_over_runs(series, tmp_path / 'f5.png'))
    _assert_png(figures.plot_metrics_over_runs(series, tmp_path / 'f5b.png', chosen=2))
    with pytest.raises(ValueError, match='out of range'):
        figures.plot_metrics_over_runs(series, tmp_path / 'bad.png', chosen=3)
    with pytest.raises(ValueError, match='no run'):
        figures.plot_metrics_over_runs([], tmp_path / 'bad.png')


def test_resample_is_exact_on_the_sample_times_and_nan_beyond(runs):
    short, long_ = analysis.time_series(runs[0]), analysis.time_series(runs[2])
    grid = long_.t
    values = figures.resample(short, 'delta', grid)
    np.testing.assert_array_equal(values[:len(short)], short.delta)
    assert np.isnan(values[len(short):]).all()
    half = grid[:5] + 0.5 * T_NS * 1e-9  # between samples: the previous sample
    np.testing.assert_array_equal(figures.resample(short, 'delta', half), short.delta[:5])

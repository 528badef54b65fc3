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

"""Offline analysis of one recorded run: time series and the metrics check (no rclpy).

One run (`RunData` from `run_data.read_run`) gives a `TimeSeries` (kappa, delta, delta~,
eta, V, V-dot, min distance, collisions and Sigma over time; the recorded /swarm/metrics,
else recomputed from the poses) and a `MetricsCheck` (the metrics recomputed from the
recorded poses with the core modules against the recorded /swarm/metrics; V and V-dot
against the controller's recorded decisions). `collision_events` (from
swarm_core.metrics) and `time_to_kappa1` are the per-run figures of merit. Summaries of
many runs, and the files they are written to, are in `swarm_analysis.summary`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from swarm_analysis.bag_metadata import run_info_value
from swarm_analysis.run_data import RunData
from swarm_core.metrics import collision_events
from swarm_core.params import SwarmClfError, SwarmParams

__all__ = [
    'CHECK_ATOL',
    'CHECK_FIELDS',
    'CHECK_RTOL',
    'MetricsCheck',
    'Mismatch',
    'TimeSeries',
    'check_metrics',
    'collision_events',
    'run_params',
    'time_series',
    'time_to_kappa1',
]

#: Relative and absolute tolerance of the metrics recompute (same float64 code).
CHECK_RTOL = 1e-9
CHECK_ATOL = 1e-12
#: Fields of /swarm/metrics that `check_metrics` recomputes from the recorded poses.
CHECK_FIELDS = ('kappa', 'delta', 'delta_tilde', 'eta', 'delta_star', 'min_distance',
                'collisions', 'v', 'v_dot')
_KAPPA_ONE = 1.0 - 1e-12


# -- one run: parameters and time series ------------------------------------------------


def run_params(run: RunData) -> tuple[SwarmParams, tuple[str, ...]]:
    """Return the run's SwarmParams (from its run description) and any warning.

    Looks for ``params`` or ``parameters`` in the run description, then in its
    ``simulator`` entry; falls back to Table 1 (`SwarmParams()`) with a warning.
    """
    for key in ('params', 'parameters'):
        values = run_info_value(run.run_info, key)
        if isinstance(values, dict):
            try:
                return SwarmParams.from_dict(values), ()
            except SwarmClfError as err:
                return SwarmParams(), (f'{run.path}: recorded parameters are invalid ({err}); '
                                       'Table 1 defaults used',)
    return SwarmParams(), (f'{run.path}: no parameters recorded; Table 1 defaults used',)


def _run_start_ns(run: RunData) -> int:
    starts = [int(a[0]) for a in (run.pose_stamps_ns, run.metrics.stamps_ns,
                                  run.switching.stamps_ns) if a.size]
    return min(starts) if starts else 0


@dataclasses.dataclass(frozen=True, eq=False)
class TimeSeries:
    """The metrics of one run over time (section 5.1 and Fig. 4-5 of the paper).

    Attributes:
        name: Run name (the bag folder name).
        stamps_ns: (M,) int64 sample stamps, ns.
        t: (M,) float64 time since the run start (first recorded stamp), s.
        kappa, delta, delta_tilde, eta, v, v_dot, min_distance: (M,) float64.
        collisions: (M,) int64 overlapping pairs per sample.
        delta_star: delta*(N).
        sigma_stamps_ns: (K',) int64 switching-string stamps, ns.
        sigma_t: (K',) float64 the same, as time since the run start, s.
        sigma: (K', N) bool switching string, True = mode 1.
        source: 'recorded' (/swarm/metrics) or 'recomputed' (from the poses, when the bag
            holds no metrics).

    """

    name: str
    stamps_ns: np.ndarray
    t: np.ndarray
    kappa: np.ndarray
    delta: np.ndarray
    delta_tilde: np.ndarray
    eta: np.ndarray
    v: np.ndarray
    v_dot: np.ndarray
    min_distance: np.ndarray
    collisions: np.ndarray
    delta_star: float
    sigma_stamps_ns: np.ndarray
    sigma_t: np.ndarray
    sigma: np.ndarray
    source: str

    def __len__(self) -> int:
        """Return the number of samples M."""
        return int(self.t.shape[0])


def _recompute(run: RunData, poses: np.ndarray, stamps_ns: np.ndarray,
               params: SwarmParams) -> dict[str, np.ndarray]:
    """Metrics message fields for poses (K, N, 3), as metrics_node computes them.

    What follows from the poses is recomputed with the core; V and V-dot are the
    controller's, from the recorded switching string of each stamp (NaN without one).
    """
    from swarm_core.metrics import compute_metrics
    k = poses.shape[0]
    m = compute_metrics(poses, params)
    out = {'kappa': np.asarray(m.kappa, float), 'delta': np.asarray(m.delta, float),
           'delta_tilde': np.asarray(m.delta_tilde, float),
           'eta': np.asarray(m.eta, float), 'delta_star': np.full(k, float(m.delta_star)),
           'min_distance': np.asarray(m.min_distance, float),
           'collisions': np.asarray(m.collisions, np.int64),
           'v': np.full(k, np.nan), 'v_dot': np.full(k, np.nan)}
    sw = run.switching
    index = {int(s): i for i, s in enumerate(sw.stamps_ns)}
    for row, stamp in enumerate(stamps_ns):
        i = index.get(int(stamp))
        if i is not None:
            out['v'][row], out['v_dot'][row] = sw.v[i], sw.v_dot[i]
    return out


def time_series(run: RunData, *, params: SwarmParams | None = None) -> TimeSeries:
    """Return the run's metrics over time.

    The recorded /swarm/metrics when the bag has them, else the metrics recomputed
    from the recorded poses (V and V-dot then from the recorded switching strings).

    Args:
        run: A run from `read_run`.
        params: Parameters for a recompute (default: `run_params(run)`).

    """
    t0 = _run_start_ns(run)
    n = run.num_robots
    sw = run.switching
    sigma_t = (sw.stamps_ns - t0) * 1e-9
    name = run.path.name
    met = run.metrics
    if len(met):
        ds = met.delta_star[np.isfinite(met.delta_star)]
        return TimeSeries(
            name, met.stamps_ns, (met.stamps_ns - t0) * 1e-9, met.kappa, met.delta,
            met.delta_tilde, met.eta, met.v, met.v_dot, met.min_distance, met.collisions,
            float(ds[-1]) if ds.size else math.nan, sw.stamps_ns, sigma_t, sw.modes,
            'recorded')
    if run.poses.shape[0] and n >= 2:
        if params is None:
            params, _ = run_params(run)
        values = _recompute(run, run.poses, run.pose_stamps_ns, params)
        return TimeSeries(
            name, run.pose_stamps_ns, (run.pose_stamps_ns - t0) * 1e-9, values['kappa'],
            values['delta'], values['delta_tilde'], values['eta'], values['v'],
            values['v_dot'], values['min_distance'], values['collisions'],
            float(values['delta_star'][0]), sw.stamps_ns, sigma_t, sw.modes,
            'recomputed')
    empty = np.zeros(0)
    return TimeSeries(name, np.zeros(0, np.int64), empty, empty, empty, empty, empty, empty,
                      empty, empty, np.zeros(0, np.int64), math.nan, sw.stamps_ns, sigma_t,
                      sw.modes, 'recorded')


def time_to_kappa1(series: TimeSeries) -> float:
    """Return the first time [s, from the run start] at which kappa = 1, NaN if never."""
    hits = np.nonzero(series.kappa >= _KAPPA_ONE)[0]
    return float(series.t[hits[0]]) if hits.size else math.nan


# -- one run: the metrics check ---------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Mismatch:
    """One recorded metric that differs from its recompute."""

    field: str
    stamp_ns: int
    t: float
    recorded: float
    recomputed: float

    def describe(self) -> str:
        """Return e.g. ``delta at t=1.320 s: recorded 5.1, recomputed 5.2``."""
        return (f'{self.field} at t={self.t:.3f} s: recorded {self.recorded!r}, '
                f'recomputed {self.recomputed!r}')


@dataclasses.dataclass(frozen=True)
class MetricsCheck:
    """Recorded /swarm/metrics against the metrics recomputed from the recorded poses.

    Attributes:
        compared: Samples compared (metrics stamps that have a complete pose set).
        unmatched: Metrics samples without a complete pose set (not compared).
        fields: Fields compared: `CHECK_FIELDS` (v and v_dot against the controller's
            decision of the same stamp; NaN for 'sa' on both sides).
        mismatches: Every differing value (relative tolerance `CHECK_RTOL`, absolute
            `CHECK_ATOL`; NaN equals NaN; collisions must be equal).
        skipped: Why the check could not run, or None.

    """

    compared: int
    unmatched: int
    fields: tuple[str, ...]
    mismatches: tuple[Mismatch, ...]
    skipped: str | None

    @property
    def ok(self) -> bool:
        """Return True when the check ran and found no mismatch."""
        return self.skipped is None and not self.mismatches

    def describe(self) -> str:
        """Return a one-line account of the check."""
        if self.skipped:
            return f'metrics not checked: {self.skipped}'
        text = (f'{self.compared} samples recomputed from the poses, '
                f'{len(self.mismatches)} mismatches')
        if self.mismatches:
            fields = sorted({m.field for m in self.mismatches})
            text += f' (in {", ".join(fields)}; first: {self.mismatches[0].describe()})'
        if self.unmatched:
            text += f'; {self.unmatched} samples without a complete pose set not compared'
        return text


def check_metrics(run: RunData, *, params: SwarmParams | None = None,
                  rtol: float = CHECK_RTOL, atol: float = CHECK_ATOL) -> MetricsCheck:
    """Recompute the metrics from the recorded poses and compare with /swarm/metrics.

    Args:
        run: A run from `read_run`.
        params: Parameters (default: `run_params(run)`).
        rtol: Relative tolerance (the same float64 code runs on both sides).
        atol: Absolute tolerance, for values near 0 (V-dot, eta).

    """
    met = run.metrics
    if not len(met):
        return MetricsCheck(0, 0, CHECK_FIELDS, (), 'the bag holds no /swarm/metrics')
    if run.num_robots < 2 or not run.poses.shape[0]:
        return MetricsCheck(0, len(met), CHECK_FIELDS, (), 'no complete pose set recorded')
    if params is None:
        params, _ = run_params(run)
    pose_index = {int(s): i for i, s in enumerate(run.pose_stamps_ns)}
    rows = [(m, pose_index[int(s)]) for m, s in enumerate(met.stamps_ns)
            if int(s) in pose_index]
    unmatched = len(met) - len(rows)
    if not rows:
        return MetricsCheck(0, unmatched, CHECK_FIELDS, (),
                            'no metrics stamp matches a complete pose set')
    mrows = np.array([m for m, _ in rows])
    prows = np.array([p for _, p in rows])
    try:
        values = _recompute(run, run.poses[prows], run.pose_stamps_ns[prows], params)
    except SwarmClfError as err:
        return MetricsCheck(0, len(met), CHECK_FIELDS, (), f'recompute failed: {err}')
    t0 = _run_start_ns(run)
    mismatches = []
    fields = CHECK_FIELDS
    for name in fields:
        recorded = np.asarray(getattr(met, name)[mrows], dtype=np.float64)
        recomputed = np.asarray(values[name], dtype=np.float64)
        if name == 'collisions':
            same = recorded == recomputed
        else:
            same = np.isclose(recorded, recomputed, rtol=rtol, atol=atol, equal_nan=True)
        for row in np.nonzero(~same)[0]:
            stamp = int(met.stamps_ns[mrows[row]])
            mismatches.append(Mismatch(name, stamp, (stamp - t0) * 1e-9,
                                       float(recorded[row]), float(recomputed[row])))
    mismatches.sort(key=lambda m: (m.stamp_ns, CHECK_FIELDS.index(m.field)))
    return MetricsCheck(len(rows), unmatched, fields, tuple(mismatches), None)

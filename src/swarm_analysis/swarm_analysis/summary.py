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

"""Summaries of recorded runs: one line per run, groups by strategy and N, files (no rclpy).

`summarize_run` turns one run (`RunData` from `run_data.read_run`, analysed by
`swarm_analysis.analysis`) into a `RunSummary`. `summarize` groups many into a
`Summary` by strategy and N, `summary_table` prints it, and the ``write_*`` functions
write it as CSV and JSON. `find_bags` and `load_runs` find and read the bags below a
folder.

Summary schema (README)
-----------------------
Per run (``runs.csv`` rows, ``summary.json`` ``runs[]``): ``path``, ``name``,
``strategy``, ``num_robots``, ``seed``, ``steps`` (metrics samples), ``duration`` [s]
(last minus first sample time), ``kappa``, ``delta``, ``delta_tilde``, ``eta`` [%] (values
at the final sample), ``delta_star``, ``time_to_kappa1`` [s] (first sample time, from the
run start, at which kappa = 1; empty/null if never), ``collisions`` (collision events: a
pair of robots starting to overlap, i.e. closer than 2 r, counted from the poses),
``collision_steps`` (samples with at least one overlapping pair), ``min_distance`` [m]
(smallest centre distance over the whole run), ``metrics_checked`` (samples recomputed),
``metrics_mismatches`` (recorded values differing from the recompute, relative tolerance
1e-9), ``complete`` (false for an incomplete bag: steps the recorder missed, a cut
file, a lost chunk, a topic of the wrong type, no sample), ``warnings`` (count; the
texts in JSON), ``completeness`` ("complete", "incomplete", or "unknown" for a sound bag
whose recorder wrote no completeness record) and ``missing`` (what the bag misses, one
line, "; " between the items; empty if nothing). Where the plant reports the physical
contacts between robot bodies (a physics plant, e.g. mujoco_plant, in its last
/swarm/simulator_info), after ``collision_steps``: ``contacts`` (contact onsets),
``contact_steps`` (physics steps with a contact), ``contact_first_time`` [s] (null/empty
if none) and ``contact_pairs`` (JSON: ``[[i, j, first time], ...]``; CSV: ``i-j`` pairs,
"; " between them); null/empty for a run whose plant reports none.

Per group (``summary.csv``: one row per strategy and N; ``summary.json`` ``groups[]``):
``strategy``, ``num_robots``, ``runs``, ``incomplete_runs``, then for each of ``delta``,
``delta_tilde``, ``eta``, ``kappa`` (final values), ``time_to_kappa1`` (over the runs that
reached kappa = 1) and ``min_distance`` (per-run minima) the columns ``<name>_mean``,
``<name>_min``, ``<name>_max``, ``<name>_std`` (population std); then ``runs_kappa1``
(runs that reached kappa = 1), ``collisions_total`` (events over all runs),
``runs_with_collision``, then, where a run reports physical contacts,
``contacts_total`` (contact onsets over the runs that report them) and
``runs_with_contact`` (null in a group none of whose runs reports them), then
``metrics_mismatches`` (total). The contact keys are in a summary only when one of its
runs reports contacts: the summaries of kinematic runs are as they were. In JSON a
group holds the same values with the statistics nested: ``{"delta": {"mean": ..,
"min": .., "max": .., "std": ..}, ...}``. ``summary.json`` is ``{"schema":
"swarm_clf.summary/1", "groups": [...], "runs": [...], "errors": ["<path>: <why it
could not be read>", ...], "refused": ["<path>: <why it was left out of its group>",
...]}``; NaN is written as null. A run refused from its group (an incomplete bag among
several, see ``swarm_analyze
--accept-incomplete``) is in neither ``groups`` nor ``runs``.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
from pathlib import Path
import re
from typing import Any, Iterable, Sequence

import numpy as np
from swarm_analysis.analysis import (check_metrics, collision_events, run_params,
                                     time_series, time_to_kappa1, TimeSeries)
from swarm_analysis.bag_errors import BagError
from swarm_analysis.run_data import read_run, RunData

__all__ = [
    'CONTACT_GROUP_FIELDS',
    'CONTACT_RUN_FIELDS',
    'GroupSummary',
    'RunSummary',
    'SUMMARY_SCHEMA',
    'STAT_FIELDS',
    'Summary',
    'describe_completeness',
    'find_bags',
    'group_fields',
    'load_runs',
    'refusal',
    'run_fields',
    'summarize',
    'summarize_run',
    'summary_table',
    'write_runs_csv',
    'write_summary_csv',
    'write_summary_json',
    'write_timeseries_csv',
]

SUMMARY_SCHEMA = 'swarm_clf.summary/1'
#: Per-group statistics of the summary, in table order.
STAT_FIELDS = ('delta', 'delta_tilde', 'eta', 'kappa', 'time_to_kappa1', 'min_distance')
#: Per-run fields of the physical contacts (after ``collision_steps``), where known.
CONTACT_RUN_FIELDS = ('contacts', 'contact_steps', 'contact_first_time', 'contact_pairs')
#: Per-group fields of the physical contacts (after ``runs_with_collision``), where known.
CONTACT_GROUP_FIELDS = ('contacts_total', 'runs_with_contact')


# -- one run: its summary ---------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class RunSummary:
    """One run's line of the summary (see the module docstring for the schema)."""

    path: str
    name: str
    strategy: str
    num_robots: int
    seed: int | None
    steps: int
    duration: float
    kappa: float
    delta: float
    delta_tilde: float
    eta: float
    delta_star: float
    time_to_kappa1: float
    collisions: int
    collision_steps: int
    min_distance: float
    metrics_checked: int
    metrics_mismatches: int
    complete: bool
    warnings: tuple[str, ...]
    completeness: str = 'complete'
    missing: str = ''
    contacts: int | None = None
    contact_steps: int | None = None
    contact_first_time: float | None = math.nan
    contact_pairs: tuple[tuple[int, int, float], ...] | None = None

    def as_dict(self, contacts: bool | None = None) -> dict[str, Any]:
        """Return the fields as a JSON-ready dict (NaN -> None).

        Args:
            contacts: Whether to give the contact fields (`CONTACT_RUN_FIELDS`, null
                where unknown); None: only where this run reports contacts.

        """
        out = dataclasses.asdict(self)
        out['warnings'] = list(self.warnings)
        if self.contact_pairs is not None:
            out['contact_pairs'] = [list(pair) for pair in self.contact_pairs]
        fields = run_fields(self.contacts is not None if contacts is None else contacts)
        return {k: _json_value(out[k]) for k in fields}

    def pairs_text(self) -> str:
        """Return the pairs that touched as ``i-j`` joined by "; " ('' if none or unknown)."""
        return '; '.join(f'{i}-{j}' for i, j, _ in self.contact_pairs or ())


def summarize_run(run: RunData, *, check: bool = True,
                  series: TimeSeries | None = None) -> RunSummary:
    """Return the summary line of one run.

    Args:
        run: A run from `read_run`.
        check: Recompute the metrics from the poses and count mismatches.
        series: Its `time_series` if already computed.

    """
    params, param_warnings = run_params(run)
    series = time_series(run, params=params) if series is None else series
    warnings = list(run.warnings) + list(param_warnings)
    status = run.status
    checked = mismatched = 0
    if check:
        result = check_metrics(run, params=params)
        checked, mismatched = result.compared, len(result.mismatches)
        if result.skipped:
            warnings.append(f'{run.path}: {result.describe()}')
        elif result.mismatches:
            warnings.append(f'{run.path}: recorded metrics differ from the recompute: '
                            f'{result.describe()}')
    if run.poses.shape[0]:
        events, steps = collision_events(run.poses, params.r)
        min_distance = _nanmin(series.min_distance)
        if not np.isfinite(min_distance):
            from swarm_core.metrics import min_pair_distance
            min_distance = float(np.min(min_pair_distance(run.poses)))
    else:
        events = int(np.sum(np.diff(series.collisions, prepend=0) > 0))
        steps = int(np.sum(series.collisions > 0))
        min_distance = _nanmin(series.min_distance)
        warnings.append(f'{run.path}: no complete pose set; collisions counted from the '
                        'recorded metrics')

    def last(values: np.ndarray) -> float:
        return float(values[-1]) if values.size else math.nan

    touched = run.contacts
    contacts: dict[str, Any] = {} if touched is None else {
        'contacts': touched.count, 'contact_steps': touched.steps,
        'contact_first_time': math.nan if touched.first_time is None else touched.first_time,
        'contact_pairs': touched.pairs}
    return RunSummary(
        path=str(run.path), name=run.path.name, strategy=run.strategy,
        num_robots=run.num_robots, seed=run.seed, steps=len(series),
        duration=float(series.t[-1] - series.t[0]) if len(series) else 0.0,
        kappa=last(series.kappa), delta=last(series.delta),
        delta_tilde=last(series.delta_tilde), eta=last(series.eta),
        delta_star=series.delta_star, time_to_kappa1=time_to_kappa1(series),
        collisions=events, collision_steps=steps, min_distance=min_distance,
        metrics_checked=checked, metrics_mismatches=mismatched, complete=status.complete,
        warnings=tuple(warnings), completeness=status.state,
        missing='; '.join(status.problems), **contacts)


def _nanmin(values: np.ndarray) -> float:
    finite = values[np.isfinite(values)]
    return float(finite.min()) if finite.size else math.nan


# -- many runs --------------------------------------------------------------------------


def _natural_key(path: Path) -> list[Any]:
    return [int(tok) if tok.isdigit() else tok.lower()
            for tok in re.split(r'(\d+)', str(path))]


def _is_bag(path: Path) -> bool:
    if path.is_file():
        return path.suffix == '.mcap'
    return path.is_dir() and ((path / 'metadata.yaml').is_file()
                              or any(p.suffix == '.mcap' for p in path.iterdir()))


def find_bags(path: str | Path) -> list[Path]:
    """Return the bags at `path`: itself if it is a bag, else the bags below it.

    A bag is a directory holding metadata.yaml or an .mcap file, or an .mcap file.
    Below a directory that is not a bag, empty directories are returned too (so that
    they are reported as empty bags) and folders of other files are skipped. The list
    is in natural order (run_2 before run_10). A path that is neither a bag nor holds
    one is returned alone, for `read_run` to say what is wrong with it.
    """
    path = Path(path)
    if not path.is_dir() or _is_bag(path):
        return [path]
    found: list[Path] = []

    def walk(folder: Path) -> None:
        for child in sorted(folder.iterdir(), key=_natural_key):
            if not child.is_dir():
                continue
            if _is_bag(child):
                found.append(child)
            elif not any(child.iterdir()):
                found.append(child)
            else:
                walk(child)

    walk(path)
    return found or [path]


def load_runs(path: str | Path) -> tuple[list[RunData], list[str]]:
    """Read every bag at `path` (see `find_bags`), never raising for a bad bag.

    Returns:
        (runs, errors): the readable runs in natural order, and one line per bag that
        could not be read at all (``"<path>: <why>"``).

    """
    runs: list[RunData] = []
    errors: list[str] = []
    for bag in find_bags(path):
        try:
            runs.append(read_run(bag))
        except BagError as err:
            errors.append(str(err))
        except Exception as err:  # noqa: BLE001 (a damaged bag must not stop the rest)
            errors.append(f'{bag}: unreadable ({type(err).__name__}: {err})')
    return runs, errors


def _stats(values: Iterable[float]) -> dict[str, float]:
    arr = np.array([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if not arr.size:
        return {'mean': math.nan, 'min': math.nan, 'max': math.nan, 'std': math.nan}
    return {'mean': float(arr.mean()), 'min': float(arr.min()), 'max': float(arr.max()),
            'std': float(arr.std())}


@dataclasses.dataclass(frozen=True)
class GroupSummary:
    """The runs of one strategy and N (see the module docstring for the schema)."""

    strategy: str
    num_robots: int
    runs: int
    incomplete_runs: int
    stats: dict[str, dict[str, float]]
    runs_kappa1: int
    collisions_total: int
    runs_with_collision: int
    metrics_mismatches: int
    contacts_total: int | None = None
    runs_with_contact: int | None = None

    def _contact_values(self, contacts: bool | None) -> dict[str, Any]:
        if not (self.contacts_total is not None if contacts is None else contacts):
            return {}
        return {'contacts_total': self.contacts_total,
                'runs_with_contact': self.runs_with_contact}

    def as_dict(self, contacts: bool | None = None) -> dict[str, Any]:
        """Return the JSON form (statistics nested, NaN -> None).

        Args:
            contacts: Whether to give the contact fields (`CONTACT_GROUP_FIELDS`, null
                where unknown); None: only where a run of the group reports contacts.

        """
        out: dict[str, Any] = {
            'strategy': self.strategy, 'num_robots': self.num_robots, 'runs': self.runs,
            'incomplete_runs': self.incomplete_runs}
        for name in STAT_FIELDS:
            out[name] = {k: _json_value(v) for k, v in self.stats[name].items()}
        out.update(runs_kappa1=self.runs_kappa1, collisions_total=self.collisions_total,
                   runs_with_collision=self.runs_with_collision,
                   **self._contact_values(contacts),
                   metrics_mismatches=self.metrics_mismatches)
        return out

    def as_row(self, contacts: bool | None = None) -> dict[str, Any]:
        """Return the flat CSV form: ``<name>_mean``, ``<name>_min``, ... columns.

        Args:
            contacts: As in `as_dict`.

        """
        row: dict[str, Any] = {'strategy': self.strategy, 'num_robots': self.num_robots,
                               'runs': self.runs, 'incomplete_runs': self.incomplete_runs}
        for name in STAT_FIELDS:
            for stat in ('mean', 'min', 'max', 'std'):
                row[f'{name}_{stat}'] = self.stats[name][stat]
        row.update(runs_kappa1=self.runs_kappa1, collisions_total=self.collisions_total,
                   runs_with_collision=self.runs_with_collision,
                   **self._contact_values(contacts),
                   metrics_mismatches=self.metrics_mismatches)
        return row


@dataclasses.dataclass(frozen=True)
class Summary:
    """Runs, their groups (by strategy and N), the bags not read and the runs refused."""

    groups: tuple[GroupSummary, ...]
    runs: tuple[RunSummary, ...]
    errors: tuple[str, ...]
    refused: tuple[str, ...] = ()

    @property
    def contacts_known(self) -> bool:
        """Return True when a run reports physical contacts (the summary has their keys)."""
        return any(r.contacts is not None for r in self.runs)

    def as_dict(self) -> dict[str, Any]:
        """Return the JSON document (schema in the module docstring)."""
        known = self.contacts_known
        return {'schema': SUMMARY_SCHEMA,
                'groups': [g.as_dict(known) for g in self.groups],
                'runs': [r.as_dict(known) for r in self.runs], 'errors': list(self.errors),
                'refused': list(self.refused)}


def describe_completeness(run: RunSummary) -> str:
    """Return ``complete bag``, ``INCOMPLETE bag: <what is missing>`` or unknown."""
    from swarm_analysis.bag_faults import BagStatus
    problems = tuple(run.missing.split('; ')) if run.missing else ()
    return BagStatus(run.completeness, problems).describe()


def refusal(run: RunSummary) -> str:
    """Return the line that refuses an incomplete run from its group."""
    return (f'{run.path}: refused from the group {run.strategy or "unknown"} N='
            f'{run.num_robots}: INCOMPLETE bag: {run.missing} (--accept-incomplete '
            'puts it in)')


def summarize(runs: Sequence[RunSummary], errors: Sequence[str] = (),
              refused: Sequence[str] = ()) -> Summary:
    """Group run summaries by (strategy, N) and compute the statistics of each group.

    Args:
        runs: The runs to group (refused ones left out already).
        errors: One line per bag that could not be read.
        refused: One line per run left out of its group (see `refusal`).

    """
    keys: list[tuple[str, int]] = []
    for run in runs:
        if (run.strategy, run.num_robots) not in keys:
            keys.append((run.strategy, run.num_robots))
    groups = []
    for strategy, n in keys:
        members = [r for r in runs if (r.strategy, r.num_robots) == (strategy, n)]
        stats = {name: _stats(getattr(r, name) for r in members) for name in STAT_FIELDS}
        touched = [r.contacts for r in members if r.contacts is not None]
        groups.append(GroupSummary(
            strategy=strategy, num_robots=n, runs=len(members),
            incomplete_runs=sum(not r.complete for r in members), stats=stats,
            runs_kappa1=sum(math.isfinite(r.time_to_kappa1) for r in members),
            collisions_total=sum(r.collisions for r in members),
            runs_with_collision=sum(r.collisions > 0 for r in members),
            metrics_mismatches=sum(r.metrics_mismatches for r in members),
            contacts_total=sum(touched) if touched else None,
            runs_with_contact=sum(c > 0 for c in touched) if touched else None))
    return Summary(tuple(groups), tuple(runs), tuple(errors), tuple(refused))


def _fmt(value: float, digits: int = 4) -> str:
    if value is None or not math.isfinite(value):
        return '-'
    return f'{value:.{digits}g}' if abs(value) < 1e4 else f'{value:.4e}'


_LABELS = {'delta': 'delta', 'delta_tilde': 'delta~', 'eta': 'eta [%]', 'kappa': 'kappa',
           'time_to_kappa1': 't(kappa=1) [s]', 'min_distance': 'min distance [m]'}


def summary_table(summary: Summary) -> str:
    """Return the summary as a printable text table, one block per strategy and N."""
    out = io.StringIO()
    if not summary.groups:
        out.write('no readable run\n')
    for g in summary.groups:
        out.write(f'{g.strategy or "(unknown strategy)"}, N = {g.num_robots}: {g.runs} runs'
                  f' ({g.incomplete_runs} incomplete, {g.metrics_mismatches} metric '
                  'mismatches)\n')
        out.write(f'  {"final value":<18}{"mean":>11}{"min":>11}{"max":>11}{"std":>11}\n')
        for name in STAT_FIELDS:
            s = g.stats[name]
            label = _LABELS[name]
            line = f'  {label:<18}' + ''.join(
                f'{_fmt(s[k]):>11}' for k in ('mean', 'min', 'max', 'std'))
            if name == 'time_to_kappa1':
                line += f'   ({g.runs_kappa1}/{g.runs} runs reach kappa = 1)'
            out.write(line + '\n')
        out.write(f'  collisions: {g.collisions_total} in total, {g.runs_with_collision} '
                  'runs with a collision\n')
        if g.contacts_total is not None:
            out.write(f'  contacts: {g.contacts_total} physical contacts between robot '
                      f'bodies in total, {g.runs_with_contact} runs with a contact\n')
    if summary.errors:
        out.write(f'{len(summary.errors)} bag(s) could not be read\n')
    if summary.refused:
        out.write(f'{len(summary.refused)} incomplete bag(s) refused from their group '
                  '(--accept-incomplete puts them in)\n')
    return out.getvalue()


def _json_value(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, np.generic):
        return _json_value(value.item())
    return value


def _csv_value(value: Any) -> Any:
    if isinstance(value, float):
        return '' if not math.isfinite(value) else repr(value)
    return value


def _write_csv(rows: list[dict[str, Any]], fields: list[str], path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open('w', newline='', encoding='utf-8') as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _csv_value(row[k]) for k in fields})
    return path


def group_fields(contacts: bool = False) -> list[str]:
    """Return the column names of summary.csv, in order (with the contact columns)."""
    fields = ['strategy', 'num_robots', 'runs', 'incomplete_runs']
    fields += [f'{name}_{stat}' for name in STAT_FIELDS
               for stat in ('mean', 'min', 'max', 'std')]
    fields += ['runs_kappa1', 'collisions_total', 'runs_with_collision']
    return fields + list(CONTACT_GROUP_FIELDS if contacts else ()) + ['metrics_mismatches']


def run_fields(contacts: bool = False) -> list[str]:
    """Return the column names of runs.csv, in order (with the contact columns)."""
    fields = [f.name for f in dataclasses.fields(RunSummary)
              if f.name not in CONTACT_RUN_FIELDS]
    if contacts:
        at = fields.index('collision_steps') + 1
        fields[at:at] = CONTACT_RUN_FIELDS
    return fields


def write_summary_csv(summary: Summary, path: str | Path) -> Path:
    """Write summary.csv: one row per strategy and N (columns: `group_fields`)."""
    known = summary.contacts_known
    return _write_csv([g.as_row(known) for g in summary.groups], group_fields(known), path)


def write_runs_csv(summary: Summary, path: str | Path) -> Path:
    """Write runs.csv: one row per run (columns: `run_fields`; warnings as a count)."""
    rows = []
    for r in summary.runs:
        row = dataclasses.asdict(r)
        row['warnings'] = len(r.warnings)
        row['contact_pairs'] = r.pairs_text()
        rows.append(row)
    return _write_csv(rows, run_fields(summary.contacts_known), path)


def write_summary_json(summary: Summary, path: str | Path) -> Path:
    """Write summary.json (schema in the module docstring; NaN as null)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(summary.as_dict(), indent=2, allow_nan=False) + '\n',
                    encoding='utf-8')
    return path


def write_timeseries_csv(series: TimeSeries, path: str | Path) -> Path:
    """Write one run's time series: t, kappa, delta, delta_tilde, eta, v, v_dot, sigma.

    ``sigma`` is the switching string at the same stamp as a bit string (robot 0 first,
    1 = mode 1), empty where no switching string was recorded for that stamp.
    """
    sigma_at = {int(stamp): ''.join('1' if b else '0' for b in row)
                for stamp, row in zip(series.sigma_stamps_ns, series.sigma)}
    rows = []
    for k in range(len(series)):
        rows.append({'t': float(series.t[k]), 'kappa': float(series.kappa[k]),
                     'delta': float(series.delta[k]),
                     'delta_tilde': float(series.delta_tilde[k]),
                     'eta': float(series.eta[k]), 'v': float(series.v[k]),
                     'v_dot': float(series.v_dot[k]),
                     'min_distance': float(series.min_distance[k]),
                     'collisions': int(series.collisions[k]),
                     'sigma': sigma_at.get(int(series.stamps_ns[k]), '')})
    return _write_csv(rows, ['t', 'kappa', 'delta', 'delta_tilde', 'eta', 'v', 'v_dot',
                             'min_distance', 'collisions', 'sigma'], path)

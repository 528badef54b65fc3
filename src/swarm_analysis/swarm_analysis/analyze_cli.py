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

"""``swarm_analyze``: summary, CSV/JSON and figures of recorded swarm bags (no ROS runtime).

Run ``swarm_analyze --help`` for the options. Bad input (a missing, empty or foreign bag,
a bag without metadata.yaml, a bag cut by a killed writer, a corrupt chunk) gives one
line on stderr per problem and the analysis of whatever is readable. The exit status is
non-zero when nothing at all was readable, when a bag is incomplete (unless
``--accept-incomplete``; among several bags an incomplete one is also left out of its
group), or with ``--strict``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
from typing import Iterable, Sequence, TextIO

PROG = 'swarm_analyze'
EXIT_OK = 0
EXIT_NOTHING_READABLE = 1
EXIT_USAGE = 2
EXIT_STRICT = 3
EXIT_INCOMPLETE = 4

_DESCRIPTION = """\
Analyse recorded swarm_clf bags (rosbag2 + MCAP) offline.

BAG_OR_DIR is one bag (a rosbag2 directory or an .mcap file) or a directory of bags
(e.g. bags/<experiment>/, searched recursively, natural order: run_2 before run_10).
For every run the metrics are recomputed from the recorded poses and compared with the
recorded /swarm/metrics (relative tolerance 1e-9); mismatches are reported.

Printed: the summary per strategy and N: mean/min/max/std of the final delta, delta~,
eta and kappa, the time to kappa = 1, the minimum distance and the collision count
(and, for a physics plant that reports them, the physical contacts between robot bodies).
Written with --out DIR: DIR/summary.csv (one row per strategy and N), DIR/runs.csv
(one row per run), DIR/summary.json (both), DIR/timeseries_<strategy>_n<N>_<run>.csv
(the chosen run's kappa, delta, delta~, eta, V, V-dot and Sigma over time) and, with
--figures, the
paper's Fig. 3-5 per strategy and N as PNG:
fig3_final_configuration_<strategy>_n<N>.png, fig4_vdot_sigma_<strategy>_n<N>.png,
fig5_metrics_<strategy>_n<N>.png.
With --animate, the chosen run as a movie: animation_<strategy>_n<N>.mp4 when ffmpeg is on
PATH, else .gif (or the file --animation names): the swarm as the /swarm/markers show it
(discs by mode, headings, links closer than 4 r, pairs closer than 2 r in red, the
clf_track target, t, kappa, delta~ and eta) above a strip of kappa and delta~ over time.
"""

_EPILOG = """\
examples:
  swarm_analyze bags/demo --figures --animate --out bags/demo_analysis
  swarm_analyze bags/reference/clf_ca_n6_seed1 --animation docs/demo.gif --speed 4
  swarm_analyze bags/table2 --out docs/table2 --figures --run-index 50
  swarm_analyze bags/table2 --csv summary.csv --json summary.json

completeness: a bag is incomplete when its recorder missed steps (its metadata.yaml
says which, per topic), or was stopped or failed before the end, or when a chunk is
lost (corrupt: its time range and messages are named) or the file is cut, a topic has
the wrong type, or it holds no sample. Each such bag gets a line on stderr saying what
it misses (one bag: its summary line too); runs.csv and summary.json have the columns
complete, completeness and missing. Of several
bags, an incomplete one is refused from its group (strategy and N): not counted in its
statistics, nor in runs.csv; summary.json lists it under "refused". Bags recorded before
the recorder wrote its completeness record count as complete when nothing was lost in
reading them ("completeness unknown").

exit status: 0 when at least one bag was readable (damaged bags are reported on stderr
and analysed as far as they can be read), 1 when nothing was readable, 2 for a usage
error, 3 with --strict when any bag had an error, a warning or a metrics mismatch, 4
when a bag is incomplete and --accept-incomplete is not given.
"""


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``swarm_analyze``."""
    parser = argparse.ArgumentParser(
        prog=PROG, description=_DESCRIPTION, epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('path', metavar='BAG_OR_DIR',
                        help='a bag directory, an .mcap file, or a directory of bags')
    parser.add_argument('--out', metavar='DIR', type=Path,
                        help='write summary.csv, runs.csv, summary.json and the chosen '
                             "run's time series here (and the figures with --figures)")
    parser.add_argument('--figures', action='store_true',
                        help='draw Fig. 3-5 as PNG into --out (default: '
                             'BAG_OR_DIR_analysis)')
    parser.add_argument('--csv', metavar='FILE', type=Path,
                        help='write the per-group summary CSV here (overrides --out)')
    parser.add_argument('--json', metavar='FILE', type=Path,
                        help='write the summary JSON here (overrides --out)')
    parser.add_argument('--runs-csv', metavar='FILE', type=Path,
                        help='write the per-run CSV here (overrides --out)')
    parser.add_argument('--timeseries', metavar='FILE', type=Path,
                        help="write the chosen run's time series CSV here (overrides --out)")
    parser.add_argument('--run-index', metavar='K', type=int,
                        help='1-based index, within each strategy and N, of the run drawn '
                             'in Fig. 3, 4 and in black in Fig. 5 (default: the middle '
                             'run, the 50th of 100)')
    movie = parser.add_argument_group('animation')
    movie.add_argument('--animate', action='store_true',
                       help='animate the chosen run of each strategy and N into --out '
                            '(default: BAG_OR_DIR_analysis)')
    movie.add_argument('--animation', metavar='FILE', type=Path,
                       help='write the animation here, .gif or .mp4 (implies --animate; '
                            'with several strategies or N, FILE_<strategy>_n<N>.<ext>)')
    movie.add_argument('--speed', metavar='X', type=_positive, default=1.0,
                       help='seconds of the run per second of video (default 1: real time)')
    movie.add_argument('--fps', metavar='F', type=_positive, default=10.0,
                       help='frames per second of video (default 10, at most 100)')
    movie.add_argument('--start', metavar='S', type=float,
                       help='time of the first frame, s from the run start (default 0)')
    movie.add_argument('--end', metavar='S', type=float,
                       help='time of the last frame at most, s from the run start '
                            '(default: the end of the run)')
    parser.add_argument('--no-check', action='store_true',
                        help='do not recompute the metrics from the poses (faster)')
    parser.add_argument('--accept-incomplete', action='store_true',
                        help='analyse incomplete bags (missed steps, lost chunks, a cut '
                             'file, a mistyped topic, no sample) like complete ones: keep '
                             'them in their group and exit 0 (they are still reported)')
    parser.add_argument('--strict', action='store_true',
                        help='exit 3 if any bag had an error, a warning or a mismatch')
    parser.add_argument('-q', '--quiet', action='store_true',
                        help='no progress bar and no per-run warnings (errors still shown)')
    return parser


def _positive(text: str) -> float:
    value = float(text)
    if not (value > 0 and value < float('inf')):
        raise argparse.ArgumentTypeError(f'{text}: a positive number is needed')
    return value


def _one_line(text: object) -> str:
    return ' '.join(str(text).split())


class _Reporter:
    """Prints one line per problem on stderr, each distinct line once."""

    def __init__(self, stream: TextIO, quiet: bool) -> None:
        self.stream = stream
        self.quiet = quiet
        self.seen: set[str] = set()
        self.errors = 0
        self.warnings = 0

    def error(self, text: str) -> None:
        self.errors += 1
        self._put(f'{PROG}: error: {_one_line(text)}')

    def warning(self, text: str) -> None:
        self.warnings += 1
        if not self.quiet:
            self._put(f'{PROG}: warning: {_one_line(text)}')

    def _put(self, line: str) -> None:
        if line not in self.seen:
            self.seen.add(line)
            print(line, file=self.stream, flush=True)


def _chosen_index(requested: int | None, count: int, label: str,
                  report: _Reporter) -> int:
    from swarm_analysis.figures import default_run_index
    if requested is None:
        return default_run_index(count)
    if 1 <= requested <= count:
        return requested - 1
    report.warning(f'--run-index {requested} is outside 1..{count} for {label}; using '
                   f'run {default_run_index(count) + 1}')
    return default_run_index(count)


def _run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from swarm_analysis.analysis import time_series
    from swarm_analysis.summary import (describe_completeness, find_bags, load_runs, refusal,
                                        summarize, summarize_run, summary_table,
                                        write_runs_csv, write_summary_csv,
                                        write_summary_json, write_timeseries_csv)
    report = _Reporter(err, args.quiet)
    path = Path(args.path)
    bags = find_bags(path)
    runs = []
    errors: list[str] = []
    iterator: Iterable[Path] = bags
    if len(bags) > 5 and not args.quiet and err.isatty():
        from tqdm import tqdm
        iterator = tqdm(bags, desc='reading bags', unit='bag', file=err)
    for bag in iterator:
        loaded, problems = load_runs(bag)
        runs.extend(loaded)
        errors.extend(problems)
    for problem in errors:
        report.error(problem)
    if not runs:
        report.error(f'nothing readable at {path}')
        return EXIT_NOTHING_READABLE
    summaries = []
    series = []
    analysed = []
    refused: list[str] = []
    grouped = len(runs) > 1
    for run in runs:
        try:
            ts = time_series(run)
            summary = summarize_run(run, check=not args.no_check, series=ts)
        except Exception as exc:  # noqa: BLE001 (one bad run must not stop the rest)
            text = f'{run.path}: cannot be analysed ({type(exc).__name__}: {exc})'
            report.error(text)
            errors.append(text)
            continue
        for text in summary.warnings:
            report.warning(text)
        if not summary.complete:
            if args.accept_incomplete:
                report.warning(f'{run.path}: INCOMPLETE bag: {summary.missing}; '
                               'analysed as it is (--accept-incomplete)')
            elif grouped:
                refused.append(refusal(summary))
                report.error(refused[-1])
                continue
            else:
                report.error(f'{run.path}: INCOMPLETE bag: {summary.missing}')
        summaries.append(summary)
        series.append(ts)
        analysed.append(run)
    runs = analysed
    if not runs and not refused:
        report.error(f'nothing analysable at {path}')
        return EXIT_NOTHING_READABLE
    grouped_summary = summarize(summaries, errors, refused)
    out.write(summary_table(grouped_summary))
    if len(runs) == 1 and not grouped:
        s = summaries[0]
        out.write(f'run {s.name}: {s.steps} samples over {s.duration:.3f} s, '
                  f'{describe_completeness(s)}, '
                  f'metrics check: {s.metrics_checked} samples, '
                  f'{s.metrics_mismatches} mismatches\n')
        if s.contacts is not None:
            out.write(f'run {s.name}: {s.collisions} collisions (centres closer than 2 r), '
                      f'{_contacts_text(s)}\n')
    out.flush()

    out_dir = args.out
    animate = args.animate or args.animation is not None
    if (args.figures or args.animate) and out_dir is None:
        out_dir = path.with_name(path.name + '_analysis')
    written = []
    targets = {
        'csv': args.csv or (out_dir / 'summary.csv' if out_dir else None),
        'runs': args.runs_csv or (out_dir / 'runs.csv' if out_dir else None),
        'json': args.json or (out_dir / 'summary.json' if out_dir else None),
    }
    if targets['csv']:
        written.append(write_summary_csv(grouped_summary, targets['csv']))
    if targets['runs']:
        written.append(write_runs_csv(grouped_summary, targets['runs']))
    if targets['json']:
        written.append(write_summary_json(grouped_summary, targets['json']))

    groups: dict[tuple[str, int], list[int]] = {}
    for i, s in enumerate(summaries):
        groups.setdefault((s.strategy, s.num_robots), []).append(i)
    for (strategy, n), members in groups.items():
        label = f'{strategy or "unknown"} N={n}'
        chosen = _chosen_index(args.run_index, len(members), label, report)
        pick = members[chosen]
        suffix = f'{strategy or "unknown"}_n{n}'
        ts_target = args.timeseries if len(groups) == 1 and args.timeseries else None
        if ts_target is None and out_dir is not None:
            ts_target = out_dir / f'timeseries_{suffix}_{runs[pick].path.name}.csv'
        if ts_target is not None:
            written.append(write_timeseries_csv(series[pick], ts_target))
        if args.figures:
            written.extend(_figures(runs, series, members, chosen, out_dir, suffix, report))
        if animate:
            target = args.animation
            if target is None:
                from swarm_analysis.animate import default_suffix
                target = out_dir / f'animation_{suffix}{default_suffix()}'
            elif len(groups) > 1:
                target = target.with_name(f'{target.stem}_{suffix}{target.suffix}')
            written.extend(_animation(runs[pick], series[pick], target, args, out, report))
    for item in written:
        out.write(f'wrote {item}\n')
    if not args.accept_incomplete and (refused or any(not s.complete for s in summaries)):
        return EXIT_INCOMPLETE
    if args.strict and (report.errors or report.warnings
                        or any(s.metrics_mismatches for s in summaries)):
        return EXIT_STRICT
    return EXIT_OK


def _contacts_text(summary) -> str:
    """Return e.g. ``2 physical contacts (3 physics steps, first at 1.234 s, pairs 0-1)``."""
    if not summary.contacts:
        return '0 physical contacts between robot bodies'
    return (f'{summary.contacts} physical contacts between robot bodies '
            f'({summary.contact_steps} physics steps, first at '
            f'{summary.contact_first_time:.3f} s, pairs {summary.pairs_text()})')


def _figures(runs, series, members, chosen, out_dir, suffix, report) -> list[Path]:
    """Draw Fig. 3-5 of one group (strategy and N); report what cannot be drawn."""
    from swarm_analysis import figures
    written = []
    pick = members[chosen]
    label = suffix.replace('_n', ', N = ')
    try:
        written.append(figures.plot_final_configuration(
            runs[pick], out_dir / f'fig3_final_configuration_{suffix}.png'))
    except ValueError as exc:
        report.warning(f'Fig. 3 not drawn for {label}: {exc}')
    written.append(figures.plot_vdot_sigma(series[pick],
                                           out_dir / f'fig4_vdot_sigma_{suffix}.png'))
    group = [series[i] for i in members]
    usable = [i for i, s in enumerate(group) if len(s)]
    if not usable:
        report.warning(f'Fig. 5 not drawn for {label}: no run has metrics samples')
        return written
    index = usable.index(chosen) if chosen in usable else \
        figures.default_run_index(len(usable))
    written.append(figures.plot_metrics_over_runs(
        [group[i] for i in usable], out_dir / f'fig5_metrics_{suffix}.png', chosen=index,
        title=f'Performance metrics over time: {label}, {len(usable)} runs'))
    return written


def _animation(run, series, target: Path, args: argparse.Namespace, out: TextIO,
               report: _Reporter) -> list[Path]:
    """Animate one run into `target`; report what cannot be animated."""
    from swarm_analysis.animate import animate_run
    from swarm_core.params import SwarmClfError
    try:
        movie = animate_run(run, target, series=series, speed=args.speed, fps=args.fps,
                            start=args.start, end=args.end)
    except (SwarmClfError, ValueError, OSError) as exc:
        report.error(f'no animation of {run.path}: {exc}')
        return []
    out.write(f'animation of {run.path.name}: {movie.frames} frames, t = {movie.start:g} to '
              f'{movie.end:g} s at {movie.speed:g}x, {movie.fps:g} fps\n')
    return [movie.path]


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``swarm_analyze``; returns the exit status (see ``--help``)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or a usage error (2)
        return int(exc.code or 0)
    try:
        return _run(args, sys.stdout, sys.stderr)
    except KeyboardInterrupt:
        print(f'{PROG}: interrupted', file=sys.stderr)
        return 130
    except BrokenPipeError:
        return EXIT_OK
    except Exception as exc:  # noqa: BLE001 (never a traceback: say what failed)
        print(f'{PROG}: error: {type(exc).__name__}: {_one_line(exc)}', file=sys.stderr)
        return EXIT_NOTHING_READABLE


if __name__ == '__main__':
    sys.exit(main())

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

"""The grid model of a sweep: its axes (`Grid`), its points (`Cell`) and their designs.

A *cell* is one point of the grid: a strategy (``clf_ca+comp`` is clf_ca with the
delay-compensating prediction of `swarm_core.links.Compensator`), N, the period T, the
link settings (delay and loss on the poses, the bits or both, pose noise) and the runs
over seeds ``seed .. seed + runs - 1`` (initial poses as `swarm_experiment` draws them:
uniform in the arena, d_bar apart; the links' random streams use the same seed per run),
and the name of the runner that simulates it (`swarm_bringup.sweep_runners.RUNNERS`).

Designs (`build_cells`): ``grid`` is the full product of the axes; ``star`` runs, for
each strategy, the first value of every axis and then each axis's other values alone
(far fewer cells, what the plots show). A compensated cell without delay or loss is the
plain cell (the prediction changes nothing there), so it is run once.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from typing import Any

from swarm_bringup.sweep_runners import RUNNERS
from swarm_core.initial import ARENA_HEIGHT, ARENA_WIDTH
from swarm_core.links import LINK_FIELDS, LinkConfig
from swarm_core.params import SwarmClfError, SwarmParams
from swarm_core.strategies import STRATEGIES, validate_strategy

__all__ = [
    'AXES',
    'COMPENSATED',
    'Cell',
    'DIRECTIONS',
    'Grid',
    'NUMERIC_AXES',
    'build_cells',
    'cell_at',
    'strategy_names',
]


#: Suffix of a strategy name that turns on the delay-compensating prediction.
COMPENSATED = '+comp'

#: Directions a delay or a loss rate applies to.
DIRECTIONS = ('both', 'poses', 'bits')


def strategy_names() -> tuple[str, ...]:
    """Return every strategy name a cell accepts (without the compensation suffix)."""
    return tuple(STRATEGIES)


def _fmt_number(value: float) -> str:
    return f'{value:g}'


@dataclasses.dataclass(frozen=True)
class Cell:
    """One point of the grid with its runs (see the module docstring).

    Attributes:
        strategy: A name of `strategy_names` (the law; its shield as the controller's).
        compensate: The delay-compensating prediction (label ``<strategy>+comp``).
        num_robots: N.
        period: Sampling period T, s.
        pose_delay, bit_delay: Link delays, samples.
        pose_loss, bit_loss: Loss probabilities per message.
        pose_noise: Std of the measured x and y, m.
        heading_noise: Std of the measured theta, rad.
        duration: Simulated time per run, s (steps = floor(duration / T)).
        seed: Seed of the first run; run k uses seed + k (poses and links).
        runs: Number of runs.
        arena: (width, height) of the initial positions, m.
        runner: Name of the runner in `RUNNERS`.

    """

    strategy: str
    compensate: bool = False
    num_robots: int = 6
    period: float = 0.033
    pose_delay: int = 0
    bit_delay: int = 0
    pose_loss: float = 0.0
    bit_loss: float = 0.0
    pose_noise: float = 0.0
    heading_noise: float = 0.0
    duration: float = 40.0
    seed: int = 0
    runs: int = 100
    arena: tuple[float, float] = (ARENA_WIDTH, ARENA_HEIGHT)
    runner: str = 'core'

    def __post_init__(self) -> None:
        """Validate the cell (the link settings through LinkConfig).

        Raises:
            SwarmClfError: Naming what is wrong.

        """
        validate_strategy(self.strategy)
        if self.runner not in RUNNERS:
            raise SwarmClfError('runner', self.runner, 'one of ' + ', '.join(RUNNERS))
        if self.num_robots < 2:
            raise SwarmClfError('num_robots', self.num_robots, 'N >= 2')
        if self.runs < 1:
            raise SwarmClfError('runs', self.runs, 'runs >= 1')
        if not (self.duration > 0 and self.period > 0
                and math.floor(self.duration / self.period + 1e-9) >= 1):
            raise SwarmClfError('duration/period', (self.duration, self.period),
                                'period > 0 and duration >= period')
        object.__setattr__(self, 'arena', tuple(float(a) for a in self.arena))
        self.links()
        self.params()

    @property
    def label(self) -> str:
        """Return the strategy as the tables show it (``clf_ca+comp`` when compensated)."""
        return self.strategy + (COMPENSATED if self.compensate else '')

    @property
    def steps(self) -> int:
        """Return the number of periods per run."""
        return int(math.floor(self.duration / self.period + 1e-9))

    def params(self) -> SwarmParams:
        """Return the robot parameters (Table 1 with this period)."""
        return SwarmParams(T=self.period)

    def links(self) -> LinkConfig:
        """Return the link settings of run 0 (run k: seed + k): the cell's LinkConfig fields."""
        return LinkConfig(**{name: getattr(self, name) for name in LINK_FIELDS})

    def canonical(self) -> Cell:
        """Return the cell that runs the same: compensation off where it changes nothing."""
        if self.compensate and not (self.pose_delay or self.bit_delay or self.pose_loss):
            return dataclasses.replace(self, compensate=False)
        return self

    @property
    def key(self) -> str:
        """Return a file-name-safe key naming every setting of the cell."""
        parts = [self.label.replace('+', '-'), f'n{self.num_robots}',
                 f'T{_fmt_number(self.period)}', f'pd{self.pose_delay}',
                 f'bd{self.bit_delay}', f'pl{_fmt_number(self.pose_loss)}',
                 f'bl{_fmt_number(self.bit_loss)}', f'pn{_fmt_number(self.pose_noise)}',
                 f'hn{_fmt_number(self.heading_noise)}', f'd{_fmt_number(self.duration)}',
                 f's{self.seed}x{self.runs}',
                 f'a{_fmt_number(self.arena[0])}x{_fmt_number(self.arena[1])}']
        if self.runner != 'core':
            parts.append(self.runner)
        return '_'.join(parts)

    def to_dict(self) -> dict[str, Any]:
        """Return the cell as a JSON-ready dict (with its label and key)."""
        out = dataclasses.asdict(self)
        out['arena'] = list(self.arena)
        out['label'] = self.label
        out['key'] = self.key
        return out

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> Cell:
        """Build a cell from `to_dict` output."""
        fields = {f.name for f in dataclasses.fields(cls)}
        kwargs = {k: v for k, v in values.items() if k in fields}
        kwargs['arena'] = tuple(kwargs.get('arena', (ARENA_WIDTH, ARENA_HEIGHT)))
        return cls(**kwargs)


@dataclasses.dataclass(frozen=True)
class Grid:
    """The axes of a sweep (see the module docstring); the first value is the baseline.

    Attributes:
        strategies: Strategy labels (``<name>`` or ``<name>+comp``).
        num_robots: Values of N.
        periods: Values of T, s.
        delays: Delays, samples, applied to `delay_on`.
        losses: Loss probabilities, applied to `loss_on`.
        noises: Pose noise std on x and y, m.
        delay_on: 'both', 'poses' or 'bits'.
        loss_on: 'both', 'poses' or 'bits'.
        heading_noise: Std of the measured theta, rad (every cell).
        design: 'grid' (full product) or 'star' (one axis at a time).
        duration, seed, runs, arena, runner: As in `Cell`.

    """

    strategies: tuple[str, ...] = ('clf_ca', 'clf_predictive')
    num_robots: tuple[int, ...] = (6,)
    periods: tuple[float, ...] = (0.033,)
    delays: tuple[int, ...] = (0,)
    losses: tuple[float, ...] = (0.0,)
    noises: tuple[float, ...] = (0.0,)
    delay_on: str = 'both'
    loss_on: str = 'both'
    heading_noise: float = 0.0
    design: str = 'grid'
    duration: float = 40.0
    seed: int = 0
    runs: int = 100
    arena: tuple[float, float] = (ARENA_WIDTH, ARENA_HEIGHT)
    runner: str = 'core'

    def to_dict(self) -> dict[str, Any]:
        """Return the grid as a JSON-ready dict."""
        out = dataclasses.asdict(self)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in out.items()}


#: Axes of a Grid that the plots put on the x axis: (file name part, axis label).
AXES = {'delays': ('delay', 'delay [samples]'), 'losses': ('loss', 'loss probability'),
        'noises': ('noise', 'pose noise std [m]'), 'periods': ('T', 'T [s]')}

#: Axes of a Grid with one value per cell (a point of the grid).
NUMERIC_AXES = ('num_robots', 'periods', 'delays', 'losses', 'noises')


def _parse_label(label: str) -> tuple[str, bool]:
    if label.endswith(COMPENSATED):
        return label[:-len(COMPENSATED)], True
    return label, False


def cell_at(grid: Grid, label: str, values: dict[str, Any]) -> Cell:
    """Return the cell of a strategy label at a point of the grid's axes (canonical).

    Args:
        grid: The grid: its directions and the settings every cell shares.
        label: Strategy label, ``<name>`` or ``<name>+comp``.
        values: A value of each of `NUMERIC_AXES`.

    Raises:
        SwarmClfError: For an unknown direction, or an invalid setting (named).

    """
    strategy, compensate = _parse_label(label)
    delay, loss = values['delays'], values['losses']
    if grid.delay_on not in DIRECTIONS:
        raise SwarmClfError('delay_on', grid.delay_on, 'one of ' + ', '.join(DIRECTIONS))
    if grid.loss_on not in DIRECTIONS:
        raise SwarmClfError('loss_on', grid.loss_on, 'one of ' + ', '.join(DIRECTIONS))
    return Cell(strategy=strategy, compensate=compensate, num_robots=values['num_robots'],
                period=values['periods'],
                pose_delay=delay if grid.delay_on in ('both', 'poses') else 0,
                bit_delay=delay if grid.delay_on in ('both', 'bits') else 0,
                pose_loss=loss if grid.loss_on in ('both', 'poses') else 0.0,
                bit_loss=loss if grid.loss_on in ('both', 'bits') else 0.0,
                pose_noise=values['noises'], heading_noise=grid.heading_noise,
                duration=grid.duration, seed=grid.seed, runs=grid.runs, arena=grid.arena,
                runner=grid.runner).canonical()


def _points(grid: Grid) -> list[dict[str, Any]]:
    axes = {name: tuple(getattr(grid, name)) for name in NUMERIC_AXES}
    for name, values in axes.items():
        if not values:
            raise SwarmClfError(name, values, 'at least one value')
    if grid.design == 'grid':
        return [dict(zip(axes, combo)) for combo in itertools.product(*axes.values())]
    if grid.design != 'star':
        raise SwarmClfError('design', grid.design, 'grid or star')
    base = {name: values[0] for name, values in axes.items()}
    points = [base]
    for name, values in axes.items():
        points += [{**base, name: v} for v in values[1:]]
    return points


def build_cells(grid: Grid) -> list[Cell]:
    """Return the distinct cells of a grid, in grid order.

    Raises:
        SwarmClfError: For an empty axis, an unknown design, direction or strategy, or
            an invalid setting (named).

    """
    if not grid.strategies:
        raise SwarmClfError('strategies', grid.strategies, 'at least one strategy')
    cells: dict[str, Cell] = {}
    for label in grid.strategies:
        for point in _points(grid):
            cell = cell_at(grid, label, point)
            cells.setdefault(cell.key, cell)
    return list(cells.values())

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

"""``swarm_robotarium_submission``: write a Robotarium experiment of the aggregation law.

The Robotarium runs plain Python scripts on its own rps, without ROS, and takes files,
not folders. The script targets its current simulator, V2 (robotarium_python_simulator
2.x, on GitHub: ``BOUNDARIES``, ``debug()``, the figure on), and finds the API at run
time, so it also runs on PyPI's rps 0.0.0. The submission is one folder of flat files:

- the main script (``swarm_clf_aggregation.py``): N robots at fixed initial poses, each
  iteration ``decide('clf_ca', poses, params, bounds=...)`` (the collision-avoidance law
  of eq. 17-23 with the collision shield, which also keeps every centre inside the arena
  less a margin), each mode's unicycle velocities through ``set_velocities``, then
  ``step``; at the end the metrics and ``debug()`` (``call_at_scripts_end()`` before V2);
- the pure swarm_core modules it imports, byte for byte, as ``swarm_core_<module>.py``
  (and ``swarm_core___init__.py``), which a small import hook in the script loads as
  ``swarm_core.<module>``. They need numpy and scipy, which rps itself needs.

The robot model is the GRITSbot profile (`swarm_core.profiles`) with the Euler
integrator, which is how rps integrates, so the shield's model is the plant's: its wheel
base is V2's, its wheel speeds are within V2's limit under V2's conversion, and its
shield keeps the axles apart so that V2's offset collision discs keep the guide's 15 cm.
The initial poses are at least d_safe + 2 x 0.05 m apart (V2 drives the robots onto them
to within 0.05 m before the experiment starts) and far enough inside the arena.
``python swarm_clf_aggregation.py --record FILE.npz``
saves the poses seen and the bits sent (for checking it here; the testbed passes no
argument).
"""

from __future__ import annotations

import argparse
import ast
import json
from pathlib import Path
import shutil
import sys
from typing import Sequence

import numpy as np
from swarm_core.initial import closest_pair, random_poses
from swarm_core.params import SwarmClfError, SwarmParams, validate_poses
from swarm_core.profiles import GRITSBOT_COLLIDER
from swarm_core.shield import OffsetCollider
from swarm_robotarium.profiles import MAX_ROBOTS, MAX_WHEEL_VELOCITY, V2, wheel_limit_excess
from swarm_robotarium.rps_plant import ARENA

__all__ = ['INIT_POSITION_ERROR', 'MAIN_SCRIPT', 'ROOT_MODULES', 'core_modules',
           'core_source', 'main', 'start_spacing', 'submission_params', 'submission_poses',
           'write_submission']

#: V2 starts the experiment once every robot is this close to its initial pose [m].
INIT_POSITION_ERROR = 0.05

#: The main script's file name.
MAIN_SCRIPT = 'swarm_clf_aggregation.py'

#: The swarm_core modules the main script imports (their imports follow).
ROOT_MODULES = ('dynamics', 'metrics', 'params', 'shield', 'strategies')

_TEMPLATE = '''\
"""Switched-CLF aggregation with collision avoidance (ICINCO 2022) on the Robotarium.

Written by swarm_robotarium_submission (swarm_clf) for the Robotarium's simulator V2
(robotarium_python_simulator 2.x: BOUNDARIES, debug()); it finds the API at run time, so
it also runs on the older rps (boundaries, call_at_scripts_end()). {n} robots start at
fixed poses; every iteration the controller of the paper (eq. 17-23) picks each robot's
mode, the collision shield demotes to mode 0 the robots whose next step would bring a
pair of axles closer than {d_safe} m (so the collision discs, {offset} m ahead of the
axles, stay {clearance} m apart) or an axle outside the arena less {bound_margin} m, and
each mode's command (v, omega) goes to set_velocities: mode 0 rotates in place, mode 1
roto-translates on a circle of {radius:.4f} m. Both commands are within V2's wheel speed
limit under its own conversion (checked at start). {iterations} iterations of 0.033 s
({duration} s).

The files swarm_core_*.py next to this script are the pure modules of swarm_core; the
hook below loads them as swarm_core.<module>.
"""

import importlib.abc
import importlib.util
import os
import sys
import tempfile

import numpy as np
import rps.robotarium as robotarium

HERE = os.path.dirname(os.path.abspath(globals().get('__file__', 'x')))
# The folder stays flat files, as the testbed takes them: no bytecode, and numba (where
# it is installed) caches its compiled kernels elsewhere.
sys.dont_write_bytecode = True
os.environ.setdefault('NUMBA_CACHE_DIR', os.path.join(tempfile.gettempdir(),
                                                      'swarm_clf_numba_cache'))


class _SwarmCoreFiles(importlib.abc.MetaPathFinder):
    """Finds swarm_core.<name> in swarm_core_<name>.py next to this script."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname == 'swarm_core':
            return importlib.util.spec_from_file_location(
                fullname, os.path.join(HERE, 'swarm_core___init__.py'),
                submodule_search_locations=[])
        if fullname.startswith('swarm_core.'):
            name = os.path.join(HERE, 'swarm_core_' + fullname.split('.', 1)[1] + '.py')
            if os.path.isfile(name):
                return importlib.util.spec_from_file_location(fullname, name)
        return None


sys.meta_path.insert(0, _SwarmCoreFiles())

from swarm_core.metrics import compute_metrics  # noqa: E402
from swarm_core.params import SwarmParams  # noqa: E402
from swarm_core.shield import Bounds  # noqa: E402
from swarm_core.strategies import decide  # noqa: E402

N = {n}
ITERATIONS = {iterations}
SHOW_FIGURE = {show_figure}
#: The robot model ({profile} profile), forward Euler as rps integrates.
PARAMETERS = {parameters}
#: The axles keep this far inside the arena [m]: the margin plus the collider's offset.
MARGIN = {bound_margin!r}
#: The collision disc as V2 checks it: its centre this far ahead of the axle [m], and
#: its diameter [m].
COLLIDER_OFFSET = {offset!r}
COLLIDER_DIAMETER = {diameter!r}
#: V2's robot constants, used where the simulator does not have them.
V2 = {{'WHEEL_RADIUS': 0.016, 'BASE_LENGTH': 0.11, 'MAX_LINEAR_VELOCITY': 0.2}}
#: x, y, theta of each robot (3 x N) [m, m, rad].
INITIAL_CONDITIONS = np.array({initial})


def constant(r, name):
    """A robot constant of the simulator (V2: NAME; older rps: name), else V2's."""
    for key in (name, name.lower()):
        if hasattr(r, key):
            return float(getattr(r, key))
    return float(V2[name])


def arena(r):
    """The arena [x_min, x_max, y_min, y_max] (V2: BOUNDARIES; older: boundaries)."""
    if hasattr(r, 'BOUNDARIES'):
        return [float(b) for b in r.BOUNDARIES]
    x0, y0, width, height = r.boundaries
    return [x0, x0 + width, y0, y0 + height]


def wheel_speeds(r, commands):
    """The wheel speeds [rad/s] of commands (2 x M), with the simulator's conversion."""
    radius, base = constant(r, 'WHEEL_RADIUS'), constant(r, 'BASE_LENGTH')
    return np.vstack([(2.0 * commands[0] - base * commands[1]) / (2.0 * radius),
                      (2.0 * commands[0] + base * commands[1]) / (2.0 * radius)])


def main(record=None):
    params = SwarmParams(**PARAMETERS)
    # Each mode's (v, omega): column 0 is mode 0, column 1 mode 1.
    modes = np.array([[params.v_t0, params.v_t1], [params.omega0, params.omega1]])
    r = robotarium.Robotarium(number_of_robots=N, show_figure=SHOW_FIGURE,
                              initial_conditions=INITIAL_CONDITIONS.copy(),
                              sim_in_real_time=SHOW_FIGURE)
    limit = constant(r, 'MAX_LINEAR_VELOCITY') / constant(r, 'WHEEL_RADIUS')
    fastest = float(np.abs(wheel_speeds(r, modes)).max())
    if fastest > limit:
        raise SystemExit('wheel speed %.4f rad/s exceeds the limit %.4f rad/s'
                         % (fastest, limit))
    xmin, xmax, ymin, ymax = arena(r)
    bounds = Bounds(xmin, xmax, ymin, ymax, MARGIN)
    ids = np.arange(N)
    seen, sent = [], []
    closest = np.inf
    for _ in range(ITERATIONS):
        poses = np.array(r.get_poses().T)  # (N, 3) [x, y, theta]
        sigma = decide('clf_ca', poses, params, bounds=bounds).sigma
        r.set_velocities(ids, modes[:, sigma.astype(int)])
        r.step()
        seen.append(poses)
        sent.append(sigma)
        discs = poses[:, :2] + COLLIDER_OFFSET * np.column_stack(
            [np.cos(poses[:, 2]), np.sin(poses[:, 2])])
        gaps = np.hypot(*(discs[:, None, :] - discs[None, :, :]).transpose(2, 0, 1))
        closest = min(closest, float(gaps[np.triu_indices(N, 1)].min()))
    final = np.array(r.get_poses().T)
    seen.append(final)
    m = compute_metrics(final, params)
    print('final: kappa = %.3f, delta = %.2f, delta~ = %.2f, eta = %.1f %%, '
          'min distance = %.4f m' % (m.kappa, m.delta, m.delta_tilde, m.eta,
                                     m.min_distance))
    print('closest collision discs: %.4f m apart (V2 flags <= %.3f m); wheel speeds '
          'up to %.4f of %.4f rad/s' % (closest, COLLIDER_DIAMETER, fastest, limit))
    if record:
        np.savez(record, poses=np.stack(seen), modes=np.stack(sent))
    finish = getattr(r, 'debug', None) or getattr(r, 'call_at_scripts_end')
    finish()


if __name__ == '__main__':
    args = sys.argv[1:]
    main(args[args.index('--record') + 1] if '--record' in args else None)
'''


def _imports(tree: ast.Module) -> tuple[set[str], set[str]]:
    """Return the swarm_core modules a module imports: (at import time, inside functions)."""
    def names(node: ast.AST) -> list[str]:
        if isinstance(node, ast.ImportFrom) and node.module and not node.level:
            found = [node.module]
        elif isinstance(node, ast.Import):
            found = [alias.name for alias in node.names]
        else:
            return []
        return [m.split('.')[1] for m in found if m.startswith('swarm_core.')]

    every = {m for node in ast.walk(tree) for m in names(node)}
    top: set[str] = set()
    todo = list(tree.body)
    while todo:
        node = todo.pop()
        top.update(names(node))
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            todo += [child for child in ast.iter_child_nodes(node) if isinstance(child, ast.stmt)]
    return top, every - top


def core_source() -> Path:
    """Return the folder of swarm_core's source files (through a symlink install)."""
    import swarm_core

    return Path(swarm_core.__file__).resolve().parent


def core_modules(roots: Sequence[str] = ROOT_MODULES) -> list[str]:
    """Return the swarm_core modules that `roots` import, themselves included, sorted.

    Every ``swarm_core.<module>`` a module imports when it is imported is followed; one
    imported only inside a function (an optional path) is followed when it exists.

    Args:
        roots: Module names inside swarm_core, e.g. 'strategies'.

    Returns:
        Module names (no package prefix).

    Raises:
        SwarmClfError: A module imported at import time has no source file.

    """
    folder = core_source()
    todo, found = list(roots), set()
    while todo:
        name = todo.pop()
        if name in found:
            continue
        path = folder / f'{name}.py'
        if not path.is_file():
            raise SwarmClfError(f'swarm_core.{name} is imported but {path} does not exist')
        found.add(name)
        needed, optional = _imports(ast.parse(path.read_text(encoding='utf-8')))
        todo += sorted(needed) + sorted(m for m in optional if (folder / f'{m}.py').is_file())
    return sorted(found)


def submission_params() -> SwarmParams:
    """Return the robot model of the submission: the GRITSbot profile, forward Euler."""
    from swarm_core.profiles import profile_params

    return profile_params('gritsbot', integrator='euler')


def start_spacing(params: SwarmParams) -> float:
    """Return the smallest distance between initial poses: d_safe + 2 INIT_POSITION_ERROR."""
    return params.d_safe + 2.0 * INIT_POSITION_ERROR


def submission_poses(n: int, *, seed: int, params: SwarmParams | None = None,
                     margin: float | None = None,
                     collider: OffsetCollider = GRITSBOT_COLLIDER) -> np.ndarray:
    """Draw N initial poses for `write_submission`, uniform in the arena.

    They are `start_spacing` apart and `margin` + the collider's offset +
    `INIT_POSITION_ERROR` inside the arena, so that where V2's initialisation leaves the
    robots, the shield's rules hold.

    Args:
        n: Number of robots.
        seed: Seed of the draw.
        params: Robot model (default `submission_params`).
        margin: The margin of `write_submission` (default r).
        collider: The collision disc.

    Returns:
        float64 (N, 3) poses [x, y, theta].

    Raises:
        SwarmClfError: When the spacing cannot be met.

    """
    params = submission_params() if params is None else params
    margin = params.r if margin is None else float(margin)
    return random_poses(n, seed=seed, width=ARENA.xmax - ARENA.xmin,
                        height=ARENA.ymax - ARENA.ymin, min_spacing=start_spacing(params),
                        center=(0.5 * (ARENA.xmin + ARENA.xmax),
                                0.5 * (ARENA.ymin + ARENA.ymax)),
                        margin=margin + collider.offset + INIT_POSITION_ERROR,
                        params=params)


def write_submission(out: str | Path, poses: np.ndarray, *, duration: float = 40.0,
                     margin: float | None = None, params: SwarmParams | None = None,
                     collider: OffsetCollider = GRITSBOT_COLLIDER,
                     show_figure: bool = True, overwrite: bool = False) -> list[Path]:
    """Write the submission folder: the main script and the swarm_core modules.

    Args:
        out: Folder to write (created).
        poses: (N, 3) initial poses, 2 <= N <= 20 (the testbed's most), inside the arena
            less `margin` + the collider's offset, at least `start_spacing` apart.
        duration: Length of the experiment [s] (iterations of rps's 0.033 s).
        margin: How far the shield keeps the collision discs' centres inside the arena
            [m] (default r); the axles keep the collider's offset further in.
        params: Robot model (default `submission_params`): V2's wheel base, wheel speeds
            within V2's limit, d_safe at least the collider's axle distance.
        collider: The collision disc V2 checks (`profiles.GRITSBOT_COLLIDER`).
        show_figure: The figure (True for the testbed; False for a quick local check).
        overwrite: Replace the files of an existing folder.

    Returns:
        The files written, the main script first.

    Raises:
        SwarmClfError: For invalid poses, margin, duration, a model V2 does not take
            or an existing folder.

    """
    params = submission_params() if params is None else params
    margin = params.r if margin is None else float(margin)
    collider = collider.validated()
    poses = validate_poses(poses, batch=False, name='initial poses')
    n = poses.shape[0]
    if not 2 <= n <= MAX_ROBOTS:
        raise SwarmClfError('number of robots N', n,
                            f'2 <= N <= {MAX_ROBOTS} (the Robotarium testbed)')
    if params.d_iw != V2['BASE_LENGTH']:
        raise SwarmClfError('d_iw', params.d_iw, f"{V2['BASE_LENGTH']} m, V2's BASE_LENGTH "
                            "(the shield's model must be V2's conversion)")
    excess = wheel_limit_excess(params)
    if excess > 0.0:
        raise SwarmClfError('wheel speeds', (params.v_r0, params.v_l0, params.v_r1,
                                             params.v_l1),
                            f"at most {MAX_WHEEL_VELOCITY} rad/s under V2's conversion "
                            f'(they ask {MAX_WHEEL_VELOCITY + excess:.4g} rad/s)')
    if params.d_safe < collider.axle_distance:
        raise SwarmClfError('d_safe', params.d_safe,
                            f'>= {collider.axle_distance:.4g} m, the axle distance that '
                            f'keeps the collision discs {collider.keep} m apart')
    if not 0.0 <= margin < 1.0:
        raise SwarmClfError('margin', margin, '0 <= margin < 1 (m)')
    bound_margin = margin + collider.offset
    xlo, xhi, ylo, yhi = ARENA._replace(margin=bound_margin).inner
    outside = np.flatnonzero((poses[:, 0] < xlo) | (poses[:, 0] > xhi)
                             | (poses[:, 1] < ylo) | (poses[:, 1] > yhi))
    if outside.size:
        raise SwarmClfError(f'initial poses: robot {int(outside[0])} at '
                            f'{poses[outside[0], :2].tolist()} is outside the arena less '
                            f'the margin, [{xlo}, {xhi}] x [{ylo}, {yhi}] m')
    i, j, dist = closest_pair(poses)
    if dist < start_spacing(params):
        raise SwarmClfError(f'initial poses: robots {i} and {j} are {dist:.4g} m apart, '
                            f'closer than d_safe + 2 x {INIT_POSITION_ERROR} = '
                            f'{start_spacing(params):.4g} m')
    if not 0.0 < duration <= 3600.0:
        raise SwarmClfError('duration', duration, '0 < duration <= 3600 (s)')
    out = Path(out)
    if out.exists() and any(out.iterdir()) and not overwrite:
        raise SwarmClfError(f'{out} exists and is not empty: pass --overwrite to replace '
                            'its files')
    out.mkdir(parents=True, exist_ok=True)
    iterations = int(round(duration / 0.033))
    text = _TEMPLATE.format(
        n=n, iterations=iterations, duration=duration, show_figure=bool(show_figure),
        parameters=json.dumps(params.to_dict()), bound_margin=bound_margin,
        d_safe=params.d_safe, offset=collider.offset, diameter=collider.diameter,
        clearance=collider.keep, profile='GRITSbot' if collider == GRITSBOT_COLLIDER
        else 'a', radius=abs(params.R1), initial=json.dumps(poses.T.tolist()))
    main_file = out / MAIN_SCRIPT
    main_file.write_text(text, encoding='utf-8')
    written = [main_file]
    folder = core_source()
    for name in ['__init__', *core_modules()]:
        target = out / f'swarm_core_{name}.py'
        shutil.copyfile(folder / f'{name}.py', target)
        written.append(target)
    return written


def _poses_arg(text: str) -> np.ndarray:
    try:
        values = [float(v) for v in text.replace(',', ' ').split()]
    except ValueError:
        raise argparse.ArgumentTypeError(f'initial poses {text!r}: numbers x0,y0,th0,x1,...')
    if not values or len(values) % 3:
        raise argparse.ArgumentTypeError('initial poses: 3 numbers (x, y, theta) per robot')
    return np.array(values).reshape(-1, 3)


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``swarm_robotarium_submission``."""
    parser = argparse.ArgumentParser(
        prog='swarm_robotarium_submission', description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog='example: swarm_robotarium_submission --out robotarium_submission --seed 7')
    parser.add_argument('--out', required=True, help='folder to write')
    parser.add_argument('--num-robots', '-n', type=int, default=6, help='N (6)')
    parser.add_argument('--seed', type=int, default=1,
                        help='seed of the random initial poses, uniform in the arena (1)')
    parser.add_argument('--initial-poses', type=_poses_arg, metavar='X0,Y0,TH0,...',
                        help='explicit initial poses instead (3 numbers per robot)')
    parser.add_argument('--duration', type=float, default=40.0, help='seconds (40)')
    parser.add_argument('--margin', type=float, default=None,
                        help='the shield keeps the collision discs this far inside the '
                        'arena [m] (r)')
    parser.add_argument('--no-figure', action='store_true',
                        help='no figure (a quick local check; the testbed wants one)')
    parser.add_argument('--overwrite', action='store_true', help='replace existing files')
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``swarm_robotarium_submission``; returns the exit status."""
    args = build_parser().parse_args(argv)
    params = submission_params()
    margin = params.r if args.margin is None else args.margin
    try:
        poses = args.initial_poses
        if poses is None:
            poses = submission_poses(args.num_robots, seed=args.seed, params=params,
                                     margin=margin)
        files = write_submission(args.out, poses, duration=args.duration, margin=margin,
                                 params=params, show_figure=not args.no_figure,
                                 overwrite=args.overwrite)
    except SwarmClfError as exc:
        print(f'swarm_robotarium_submission: {exc}', file=sys.stderr)
        return 2
    print(f'wrote {len(files)} files to {args.out}: main file {files[0].name}, and '
          + ', '.join(f.name for f in files[1:]))
    if args.no_figure:
        print(f'check it: cd {args.out} && python {files[0].name}   (rps prints its errors)')
    else:
        print('upload every file, the main file marked as such (check it first with '
              'the Robotarium simulator V2, MPLBACKEND=Agg)')
    return 0


if __name__ == '__main__':
    sys.exit(main())

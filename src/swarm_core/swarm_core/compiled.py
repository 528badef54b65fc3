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

"""numba's compiler as swarm_core's compiled functions use it, or plain-Python stand-ins.

Every compiled function of swarm_core (`swarm_core.kernels`, `swarm_core.shield_kernels`,
`swarm_core.predictive_setup`, `swarm_core.predictive_kernels`, `swarm_core.treecode`)
is decorated ``@jit(**OPTIONS)`` (plus its own parallel or fastmath options) and loops
with `prange` where it runs in parallel.

numba is optional: without it `jit` returns the function unchanged and `prange` is
``range``, so these modules still import (their functions are then plain, slow Python)
and the laws use NumPy. Importing this module imports numba: the laws import the
compiled modules only when a kernel needs them.

The compiled functions are cached (``cache=True``) in the ``__pycache__`` folder beside
the module that defines them (numba's default; NUMBA_CACHE_DIR moves it): the first
call with an empty cache compiles them (seconds), later processes load them.
"""

from __future__ import annotations

from typing import Any, Callable, TypeVar

import numpy as np

try:
    import numba
except ImportError:  # pragma: no cover - the venv pins numba
    numba = None  # type: ignore[assignment]  # numba absent: the stand-ins below

__all__ = ['OPTIONS', 'flat', 'jit', 'prange']

#: Options of every compiled function: cached on disk, IEEE division (inf/NaN, no
#: ZeroDivisionError), and the GIL released while it runs.
OPTIONS = {'cache': True, 'error_model': 'numpy', 'nogil': True}


_Function = TypeVar('_Function', bound=Callable[..., Any])


def _unchanged(function: _Function) -> _Function:  # pragma: no cover - without numba
    """Return the function unchanged (numba is not installed)."""
    return function


def jit(**options: Any) -> Callable[[_Function], _Function]:
    """Return numba's njit decorator with these options, or `_unchanged` without numba.

    Typed as returning the function: the compiled function (a numba dispatcher) is
    called with the function's arguments and returns what it returns.
    """
    if numba is None:  # pragma: no cover - without numba
        return _unchanged
    compiler: Callable[[_Function], _Function] = numba.njit(**options)
    return compiler


#: numba.prange, or range without numba.
prange: Callable[..., Any] = range if numba is None else numba.prange


def flat(a: np.ndarray) -> np.ndarray:
    """Return a C-contiguous float64 copy (or view) of a, flattened."""
    return np.ascontiguousarray(a, dtype=np.float64).reshape(-1)

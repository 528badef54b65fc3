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


"""Committed result files that are rewritten only when their values change.

A summary (JSON, CSV, a table) written on another machine differs from the committed one
in the 16th digit: NumPy picks its SIMD kernels (summation order, sin and cos) by CPU, so
the same float64 code rounds differently from one CPU to the next. `write_stable` keeps
the committed file when the new text says the same thing: every piece of text that is not
a number, every integer and every non-finite marker identical, every other number equal
within `RTOL` relative or `ATOL` absolute. Anything else rewrites the whole file.

Pure module (no rclpy).
"""

from __future__ import annotations

import math
from pathlib import Path
import re

__all__ = ['ATOL', 'RTOL', 'same_values', 'write_stable']

#: Relative tolerance of a float: a rounding difference is a few units in the 16th digit
#: (eps = 2.2e-16) times the number of terms summed (at most a few thousand here: runs,
#: robots, steps), far below 1e-12; the reports print at most 4 decimals.
RTOL = 1e-12

#: Absolute tolerance, for values that are 0 up to rounding (the std of equal values, a
#: V-dot at rest): the summaries' values are m, s, m^2 and percent of magnitude at most
#: about 1e3, whose rounding is below 1e-12 as for RTOL.
ATOL = 1e-12

# A decimal number, optionally signed, with an optional exponent.
_NUMBER = re.compile(r'[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?')


def _split(text: str) -> tuple[list[str], list[str]]:
    """Return the text between the numbers and the numbers of `text`."""
    return _NUMBER.split(text), _NUMBER.findall(text)


def _is_integer(token: str) -> bool:
    return not any(c in token for c in '.eE')


def same_values(old: str, new: str, *, rtol: float = RTOL, atol: float = ATOL) -> bool:
    """Return whether two texts are equal up to float rounding.

    Args:
        old: The committed text.
        new: The text just made.
        rtol: Relative tolerance of a number written as a float.
        atol: Absolute tolerance of a number written as a float.

    Returns:
        True when the text between the numbers is identical, the numbers are as many,
        each integer is identical and each float (a number with '.' or an exponent, in
        both texts) is within ``atol + rtol * |old|`` of the old one.

    """
    old_text, old_numbers = _split(old)
    new_text, new_numbers = _split(new)
    if old_text != new_text or len(old_numbers) != len(new_numbers):
        return False
    for a, b in zip(old_numbers, new_numbers):
        if a == b:
            continue
        if _is_integer(a) or _is_integer(b):
            return False
        x, y = float(a), float(b)
        if not (math.isfinite(x) and math.isfinite(y)) or abs(x - y) > atol + rtol * abs(x):
            return False
    return True


def write_stable(path: str | Path, text: str, *, rtol: float = RTOL,
                 atol: float = ATOL) -> bool:
    """Write `text` to `path` unless the file there already says the same (`same_values`).

    Args:
        path: The file (its folder is made if missing).
        text: The new content.
        rtol: Relative tolerance of a float.
        atol: Absolute tolerance of a float.

    Returns:
        True when the file was written, False when the one there was kept.

    """
    path = Path(path)
    try:
        old = path.read_bytes().decode('utf-8')  # line ends as they are (csv: CR LF)
    except (FileNotFoundError, UnicodeDecodeError):
        old = None
    if old is not None and same_values(old, text, rtol=rtol, atol=atol):
        return False
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(text.encode('utf-8'))
    return True

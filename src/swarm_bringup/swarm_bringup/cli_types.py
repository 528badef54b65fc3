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

"""Argument types that swarm_experiment and swarm_sweep share (argparse ``type=``)."""

from __future__ import annotations

import argparse

__all__ = ['arena']


def arena(text: str) -> tuple[float, float]:
    """Return the (width, height) of ``WIDTHxHEIGHT`` in m, e.g. ``3.2x2.0``.

    Raises:
        argparse.ArgumentTypeError: Not two numbers joined by x, or one of them not > 0
            (NaN included).

    """
    try:
        width, height = (float(v) for v in text.lower().split('x'))
    except ValueError:
        raise argparse.ArgumentTypeError(f'arena {text!r}: use WIDTHxHEIGHT in m, e.g. 3.2x2.0')
    if not (width > 0 and height > 0):
        raise argparse.ArgumentTypeError(f'arena {text!r}: width and height must be > 0')
    return width, height

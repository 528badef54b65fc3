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

"""The resumable store of a sweep: one summary file per cell, written atomically.

A cell's summary document goes to ``OUT/cells/<cell key>.json`` (compact JSON) as soon
as the cell is done, through a temporary file renamed into place, so a file is whole or
absent. A cell whose file parses, is in the summary schema and names the same cell is
finished: a second run with the same grid skips it, so an interrupted sweep resumes
where it stopped, and a damaged file is run again.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from swarm_analysis.summary import SUMMARY_SCHEMA
from swarm_bringup.sweep_grid import Cell

__all__ = ['CellStore', 'write_atomic']


def write_atomic(path: Path, text: str) -> None:
    """Write text to path through a temporary file renamed into place."""
    tmp = path.with_name(f'.{path.name}.{os.getpid()}.tmp')
    tmp.write_text(text, encoding='utf-8')
    os.replace(tmp, path)


class CellStore:
    """The summary files of a sweep's cells, in OUT/cells."""

    def __init__(self, out: str | Path) -> None:
        """Open the store of output folder `out` (nothing is created yet)."""
        self.folder = Path(out) / 'cells'

    def path(self, cell: Cell) -> Path:
        """Return the path of a cell's summary file."""
        return self.folder / f'{cell.key}.json'

    def finished(self, cell: Cell) -> bool:
        """Return whether the cell's file holds its summary (see the module docstring)."""
        path = self.path(cell)
        try:
            doc = json.loads(path.read_text(encoding='utf-8'))
        except (OSError, ValueError):
            return False
        stored = dict(doc.get('cell', {}))
        stored.pop('wall_time', None)
        return doc.get('schema') == SUMMARY_SCHEMA and stored == cell.to_dict()

    def write(self, cell: Cell, doc: dict[str, Any]) -> None:
        """Write a cell's summary document (compact JSON, atomically)."""
        write_atomic(self.path(cell),
                     json.dumps(doc, separators=(',', ':'), allow_nan=False) + '\n')

    def read(self, cell: Cell) -> dict[str, Any]:
        """Return a finished cell's summary document."""
        return json.loads(self.path(cell).read_text(encoding='utf-8'))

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

"""The one exception family of swarm bags: `BagError`, and `BagWriteError` for a failed write.

Both derive from `swarm_core.params.SwarmClfError`; their messages name the bag path and
what is wrong with it.
"""

from __future__ import annotations

from swarm_core.params import SwarmClfError

__all__ = [
    'BagError',
    'BagWriteError',
]


class BagError(SwarmClfError):
    """A bag is missing, empty, foreign, unreadable, or a writer was misused.

    The message names the bag path and what is wrong with it.
    """

    def __init__(self, message: str) -> None:
        """Build the error from its message."""
        super().__init__(message)


class BagWriteError(BagError):
    """Writing a bag failed (an OSError such as ENOSPC); raised once, then the writer is failed.

    The message names the bag, the OS error, and what the bag still holds.
    """

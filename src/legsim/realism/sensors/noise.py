"""Standard normal numbers drawn in blocks, so that a per-step kernel reads one row instead of
calling the generator (rng.normal() costs ~2 µs a call; a block of 4096 rows costs ~25 ns a row).

Same generator state, same rows: the numbers are a deterministic function of the seed.
"""

import numpy as np

BLOCK_ROWS = 4096  # rows drawn per refill


class NormalBlock:
    """A (rows, width) block of N(0, 1) numbers from ``rng``, handed out one row at a time and
    refilled in place (no allocation) when used up.

    values: (rows, width) the current block; a kernel reads ``values[next_row()]``.
    """

    def __init__(self, rng: np.random.Generator, width: int, rows: int = BLOCK_ROWS):
        self._rng = rng
        self.values = np.empty((rows, width))
        self._rng.standard_normal(out=self.values)
        self._rows, self._row = rows, -1

    def next_row(self) -> int:
        """Index of the next unused row of ``values`` (drawing a new block when all are used)."""
        row = self._row + 1
        if row == self._rows:
            self._rng.standard_normal(out=self.values)
            row = 0
        self._row = row
        return row

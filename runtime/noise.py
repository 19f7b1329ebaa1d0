"""Per-scenario, per-block random streams: reproducible whatever the batch or chunking.

Scenario ``b`` with seed ``s`` gives block ``path`` the generator PCG64([s, crc32(path)]),
so a scenario's noise does not depend on its position in the batch or on other blocks.
Draws are made in chunks (a generator's stream is the same however it is cut).
"""

from __future__ import annotations

import zlib

import numpy as np


def generator(seed: int, path: str) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64([int(seed), zlib.crc32(path.encode())]))


class NoiseStream:
    """Standard-normal draws (B, size) for one block, one call per update.

    Scenario b's generator is made when first asked for (:meth:`gen`; ~20-40 us each, so
    the compiled backend's threads make their own scenarios' while the others step);
    ``gens`` makes every one."""

    def __init__(self, seeds, path: str, size: int, chunk: int = 4096):
        self.seeds, self.path = list(seeds), path
        self._gens: list[np.random.Generator | None] = [None] * len(self.seeds)
        self.size = size
        self.chunk = chunk
        self.buffer = np.zeros((len(self.seeds), 0, size))
        self.pos = 0

    def gen(self, b: int) -> np.random.Generator:
        """Scenario ``b``'s generator."""
        if self._gens[b] is None:
            self._gens[b] = generator(self.seeds[b], self.path)
        return self._gens[b]

    @property
    def gens(self) -> list[np.random.Generator]:
        """Every scenario's generator, in batch order."""
        return [self.gen(b) for b in range(len(self._gens))]

    def draw(self) -> np.ndarray:
        if self.pos >= self.buffer.shape[1]:
            self.buffer = np.stack(
                [g.standard_normal(self.chunk * self.size).reshape(self.chunk, self.size)
                 for g in self.gens]
            )
            self.pos = 0
        w = self.buffer[:, self.pos, :]
        self.pos += 1
        return w

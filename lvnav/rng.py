"""Seeded random generators, one per random element of a run (DESIGN section 7).

A run is fixed by one integer seed. Each random element (a sensor's noise, the density
dispersion, the thrust errors ...) takes its own generator, derived from that seed and the
element's name, so adding an element never changes the draws of the others, and the same seed
gives the same draws on any machine and in any worker process.
"""

import hashlib

import numpy as np


def _name_key(name: str) -> int:
    """A stable 64-bit integer for ``name`` (Python's ``hash`` is salted per process)."""
    return int.from_bytes(hashlib.sha256(name.encode("utf-8")).digest()[:8], "little")


def element_rng(seed: int, name: str) -> np.random.Generator:
    """The generator of the random element ``name`` in the run of ``seed``."""
    if seed < 0:
        raise ValueError(f"seed must be non-negative, got {seed}")
    return np.random.default_rng(np.random.SeedSequence([int(seed), _name_key(name)]))


NOISE_BLOCK_SAMPLES = 1000
"""Samples per block of a sensor's noise (:class:`NoiseBlocks`)."""


class NoiseBlocks:
    """A sensor's standard normals, ``width`` per sample, drawn a block of samples at a time.

    Block b is ``default_rng(SeedSequence([seed, b])).standard_normal((block, width))`` and
    sample k is row ``k % block`` of block ``k // block``: a pure function of the seed and the
    sample index, so a cloned or restarted context gets the same numbers. The current block is
    kept as a plain attribute (a cache of that function, not state).
    """

    def __init__(self, seed: int, width: int, block: int = NOISE_BLOCK_SAMPLES):
        self.seed = int(seed)
        self.width = int(width)
        self.block = int(block)
        self._index = -1  # the cached block (none yet)
        self._rows = None

    def row(self, k: int) -> list[float]:
        """Sample ``k``'s ``width`` normals, a fresh list."""
        b, r = divmod(int(k), self.block)
        if b != self._index:
            rng = np.random.default_rng(np.random.SeedSequence([self.seed, b]))
            self._rows = rng.standard_normal((self.block, self.width))
            self._index = b
        return self._rows[r].tolist()

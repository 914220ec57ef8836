"""Seeds of the random choices: one 32-bit seed per (root seed, iteration, purpose).

Every random choice of a run (the initial design, a network's initialisation, a search's start
vectors, a baseline's proposals) takes a seed derived here from
the run's one ``seed``, so a run is repeatable and a resumed run re-derives the same decisions.
"""

from __future__ import annotations

import zlib

import numpy as np

__all__ = ["derive_seed"]


def derive_seed(seed: int, iteration: int, purpose: str) -> int:
    """A 32-bit seed for one random choice, from (root seed, iteration, purpose)."""
    ss = np.random.SeedSequence([int(seed), int(iteration) + 1, zlib.crc32(purpose.encode())])
    return int(ss.generate_state(1, dtype=np.uint32)[0])

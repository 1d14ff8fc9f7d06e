"""Named, independent random generators derived from the one seed in ``params.yaml``."""

from __future__ import annotations

import zlib

import numpy as np


def rng_for(seed: int, *keys: str | int) -> np.random.Generator:
    """A generator for the stream named by ``keys`` under the root ``seed``.

    Streams with different keys are statistically independent, and a stream does not
    change when others are added: demonstration 3 is the same whether 10 or 12 are
    generated.
    """
    spawn_key = tuple(k if isinstance(k, int) else zlib.crc32(k.encode()) for k in keys)
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=spawn_key))

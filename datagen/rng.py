"""Deterministic random generators keyed by names and numbers.

Every random choice in datagen comes from a `numpy.random.Generator` made here from a
key such as (seed, "vln", "train", episode_index), so the same key gives the same stream
on any machine, worker count or shard count. Never the global RNG.
"""

from __future__ import annotations

import hashlib

import numpy as np


def key_entropy(*key: int | str) -> int:
    """A stable 128-bit integer for a tuple of ints and strings (not Python's salted hash)."""
    text = "\x1f".join(f"{type(k).__name__}:{k}" for k in key)
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:16], "little")


def make_rng(*key: int | str) -> np.random.Generator:
    """A PCG64 generator whose stream depends only on `key`."""
    return np.random.Generator(np.random.PCG64(key_entropy(*key)))

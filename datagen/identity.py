"""What an episode, a scene and a shard are for a config: pure functions of (config, index).

Shard k holds episodes [k * E, (k + 1) * E) in index order; episode i draws its randomness
from (seed, task, split, i) and its scene from (seed, split, i // episodes_per_scene), so the
shard layout and the worker count change how work is grouped, never what is made. A slice
of a recipe draws its scenes from a part of the split's seed range of its own, so no two
slices share a scene, and its episodes from streams of their own.
"""

from __future__ import annotations

import math

import numpy as np

from datagen.config import RolloutConfig
from datagen.rng import key_entropy, make_rng
from datagen.store import layout
from datagen.world import scenegen


def scene_range(config: RolloutConfig) -> tuple[int, int]:
    """The scene seeds a config draws from: its part of its split's range."""
    lo, hi = scenegen.SPLITS[config.split]
    k, n = config.scene_part
    return lo + (hi - lo) * k // n, lo + (hi - lo) * (k + 1) // n


def scene_seed(config: RolloutConfig, index: int) -> int:
    lo, hi = scene_range(config)
    scene_index = index // config.episodes_per_scene
    if config.scene_part == (0, 1):  # the whole split: hashed picks, as datasets made before parts have them
        return lo + key_entropy("scene-pick", config.seed, config.split, scene_index) % (hi - lo)
    # a part of its own: a seeded permutation of the part, so no scene repeats before the part runs out
    m = hi - lo
    a = key_entropy("scene-perm", config.seed, config.split, *config.scene_part) % m
    while math.gcd(a, m) != 1:
        a = (a + 1) % m
    b = key_entropy("scene-offset", config.seed, config.split, *config.scene_part) % m
    return lo + (a * scene_index + b) % m


def scene_count(config: RolloutConfig, episodes: int) -> int:
    """How many distinct scenes episodes 0..episodes-1 of a config run in: a part of the split
    is a permutation, so exactly min(scene indices, part size); the whole split's hashed picks
    are counted (up to COUNT_LIMIT scene indices, beyond which the count is the indices')."""
    n = -(-episodes // config.episodes_per_scene)
    lo, hi = scene_range(config)
    if config.scene_part != (0, 1) or n > COUNT_LIMIT:
        return min(n, hi - lo)
    return len({scene_seed(config, i * config.episodes_per_scene) for i in range(n)})


COUNT_LIMIT = 100_000


def scene_radius(config: RolloutConfig) -> float:
    """The robot radius a config's scenes are generated for (doorways wide enough for it)."""
    return scenegen.radius_for(config.radius_m[1])


def shard_episodes(config: RolloutConfig, shard: int) -> range:
    e = config.episodes_per_shard
    return range(shard * e, (shard + 1) * e)


def shard_name(config: RolloutConfig, shard: int) -> layout.ShardName:
    return layout.ShardName(config.task, config.source, config.split, config.config_hash, shard)


def episode_id(config: RolloutConfig, index: int) -> str:
    return layout.episode_id(config.task, config.source, config.split, config.seed, index)


def episode_rng(config: RolloutConfig, index: int, attempt: int) -> np.random.Generator:
    """The randomness of planning episode `index` (attempt k after k failed samplings); a
    slice with a part of the world of its own draws its own streams too."""
    part = () if config.scene_part == (0, 1) else ("part", *config.scene_part)
    return make_rng(config.seed, config.task, config.split, index, attempt, *part)


def lowlevel_rng(seed: int, split: str, index: int) -> np.random.Generator:
    """Which low-level windows are cut from episode `index` (augment cuts the same later)."""
    return make_rng(seed, "lowlevel", split, index)


def dagger_rng(config: RolloutConfig, index: int) -> np.random.Generator:
    """Whose turn each step of a DAgger episode is (the coin of beta)."""
    return make_rng(config.seed, "dagger", config.task, config.split, config.dagger_round, index)

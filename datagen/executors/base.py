"""What every executor shares (in the spirit of datatrove's executors): deciding whether a
shard is done, in one place, and recording a finished shard in the dataset manifest."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable

from datagen.config import RolloutConfig
from datagen.errors import StoreError
from datagen.identity import shard_episodes, shard_name
from datagen.store import layout
from datagen.store.manifest import DatasetManifest, ShardManifest, record_shard

WORKER_ENV = {"LP_NUM_THREADS": "0", "MUJOCO_GL": "egl"}  # llvmpipe rasterizes in the calling thread


def usable_cores() -> int:
    """Cores this process may run on: its CPU affinity (what taskset, cgroups and cluster
    schedulers grant), not the machine's count."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # no affinity on this OS
        return os.cpu_count() or 1


def shard_is_done(root: Path, config: RolloutConfig, shard: int, episodes: range | None = None) -> bool:
    """A shard counts as done only if its manifest reads, carries this config's hash and
    episode range, and every file it lists exists at its recorded size."""
    d = layout.shard_dir(root, shard_name(config, shard))
    try:
        m = ShardManifest.load(d)
    except StoreError:
        return False
    r = shard_episodes(config, shard) if episodes is None else episodes
    return m.config_hash == config.config_hash and m.episodes_range == (r.start, r.stop) and m.files_present(d)


class Executor:
    """Runs the shards `todo` (shard index, its episodes) of one config under `root`, recording
    each as it lands; `tick(episodes, frames)` reports progress as episodes finish."""

    def __init__(self, config: RolloutConfig, root: Path, tick: Callable[[int, int], None]):
        self.config, self.root, self.tick = config, Path(root), tick

    def run(self, todo: list[tuple[int, range]]) -> list[ShardManifest]:
        raise NotImplementedError

    def record(self, manifest: ShardManifest) -> None:
        record_shard(self.root, manifest)

    def reconcile(self, plan: dict[int, range]) -> None:
        """Record shards that landed on disk while the run was being stopped (a worker
        renamed its shard into place before the driver could record it)."""
        listed = DatasetManifest.load(self.root).shards
        for k, r in plan.items():
            if str(shard_name(self.config, k)) not in listed and shard_is_done(self.root, self.config, k, r):
                self.record(ShardManifest.load(layout.shard_dir(self.root, shard_name(self.config, k))))

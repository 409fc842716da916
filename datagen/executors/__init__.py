"""Where shards run: this process, a local process pool, or Ray, over one `run_shard`."""

from __future__ import annotations

from datagen.executors.base import Executor, shard_is_done, usable_cores
from datagen.executors.local import InlineExecutor, PoolExecutor

__all__ = ["Executor", "InlineExecutor", "PoolExecutor", "shard_is_done", "usable_cores"]

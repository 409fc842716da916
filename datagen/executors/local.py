"""Shards on this machine: in this process (one worker), or on a pool of worker processes.

Workers are started with `spawn` (never forked after an EGL context exists), each with its
own renderer and `LP_NUM_THREADS=0`. A lone worker with a spare core plans in a helper
process ahead of its renderer; when every core renders, planning runs inline.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from datagen.config import RolloutConfig
from datagen.errors import StoreError
from datagen.executors.base import WORKER_ENV, Executor, usable_cores
from datagen.shard import run_shard
from datagen.store.manifest import ShardManifest
from datagen.tasks import load_plugins, plugin_modules


class InlineExecutor(Executor):
    """One shard after another in this process; the planner starts on the next shard early."""

    def __init__(self, config, root, tick, plan_inline: bool = False):
        super().__init__(config, root, tick)
        self.plan_inline = plan_inline

    def run(self, todo: list[tuple[int, range]]) -> list[ShardManifest]:
        out = []
        for (k, r), after in zip(todo, todo[1:] + [None]):
            m = run_shard(self.config, k, self.root, self.tick, plan_inline=self.plan_inline,
                          then=None if after is None else after[1], episodes=r)
            self.record(m)
            out.append(m)
        return out


class PoolExecutor(Executor):
    def __init__(self, config, root, tick, workers: int):
        super().__init__(config, root, tick)
        self.workers = workers

    def run(self, todo: list[tuple[int, range]]) -> list[ShardManifest]:
        ctx = mp.get_context("spawn")
        q = ctx.Queue()
        manifests = []
        n = min(self.workers, len(todo))
        inline = n >= usable_cores()  # every core renders: no planner processes beside them
        with ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=_init_worker,
                                 initargs=(q, inline, plugin_modules())) as pool:
            pending = {pool.submit(_worker_shard, self.config, k, str(self.root), r) for k, r in todo}
            try:
                while pending:
                    done, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
                    self._drain(q)
                    for fut in done:
                        try:
                            m = fut.result()
                        except BrokenProcessPool:
                            raise StoreError(f"a worker process died (killed, or out of memory) after "
                                             f"{len(manifests)} of {len(todo)} shards; every finished shard is "
                                             "kept: rerun with --resume") from None
                        self.record(m)
                        manifests.append(m)
                self._drain(q)
            except BaseException:
                for fut in pending:
                    fut.cancel()
                for proc in list(getattr(pool, "_processes", {}).values()):  # stop now, not after their shards
                    proc.terminate()
                raise
        return sorted(manifests, key=lambda m: m.shard_index)

    def _drain(self, q) -> None:
        while True:
            try:
                episodes, frames = q.get_nowait()
            except queue.Empty:
                return
            self.tick(episodes, frames)


_QUEUE = None
_INLINE = False


def _init_worker(q, inline: bool, plugins) -> None:
    global _QUEUE, _INLINE
    _QUEUE, _INLINE = q, inline
    os.environ["LP_NUM_THREADS"] = WORKER_ENV["LP_NUM_THREADS"]
    os.environ.setdefault("MUJOCO_GL", WORKER_ENV["MUJOCO_GL"])
    load_plugins(plugins)


def _worker_tick(episodes: int, frames: int) -> None:
    _QUEUE.put((episodes, frames))


def _worker_shard(config: RolloutConfig, shard: int, root: str, episodes: range) -> ShardManifest:
    return run_shard(config, shard, Path(root), _worker_tick, plan_inline=_INLINE, episodes=episodes)

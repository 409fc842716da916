"""The runner: make (or finish) the shards of one config under an output root.

It checks the request, takes the output lock, decides which shards are done (resume), hands
the rest to an executor (this process, a local pool, or Ray: the same `run_shard` either
way), shows one progress bar of episodes with frames/s, and on any failure leaves only
whole shards, every one of them recorded in the dataset manifest.
"""

from __future__ import annotations

import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

from datagen.config import RolloutConfig
from datagen.errors import ConfigError, StoreError
from datagen.executors import InlineExecutor, PoolExecutor, shard_is_done, usable_cores
from datagen.executors.ray import RayExecutor
from datagen.identity import shard_episodes, shard_name
from datagen.planning import Planner, close_planner
from datagen.progress import bar as progress_bar_of
from datagen.store import layout
from datagen.store.lock import OutputLock
from datagen.store.manifest import ShardManifest, record_run

MAX_SHARDS = 1_000_000
MAX_WORKERS = 1024
EXECUTORS = ("local", "ray")


@dataclass
class RunReport:
    root: Path
    written: list[str]
    skipped: list[str]
    episodes: int
    frames: int
    samples: int
    dropped: dict
    seconds: float


def prepare_output(root: Path) -> None:
    try:
        layout.shards_dir(root).mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"cannot create output directory {root}: {e.strerror}; choose another --out") from None
    if not os.access(root, os.W_OK):
        raise ConfigError(f"output directory {root} is not writable; choose another --out")


def run(config: RolloutConfig, shards: int, root: Path, workers: int = 1, resume: bool = False,
        progress_bar: bool = True, command: str = "", executor: str = "local", address: str | None = None,
        on_progress=None, episodes: dict[int, range] | None = None) -> RunReport:
    """Make (or finish, with `resume`) `shards` shards of `config` under `root`: shard k holds
    episodes [kE, (k + 1)E), or with `episodes` the shards named there, each its episode range
    (a recipe's top-up stages). `on_progress(episodes, frames)` is called as episodes finish."""
    if executor not in EXECUTORS:
        raise ConfigError(f"unknown executor {executor!r}; use {' or '.join(EXECUTORS)}")
    if episodes is None and not 1 <= shards <= MAX_SHARDS:
        raise ConfigError(f"--shards must be 1-{MAX_SHARDS:,d}, got {shards}")
    if not 1 <= workers <= MAX_WORKERS:
        raise ConfigError(f"--workers must be 1-{MAX_WORKERS}, got {workers}")
    root = Path(root)
    plan = episodes if episodes is not None else {k: shard_episodes(config, k) for k in range(shards)}
    prepare_output(root)
    t0 = time.perf_counter()
    alone = workers == 1 and usable_cores() == 1  # no spare core for a planner process
    with OutputLock(root):
        if workers == 1 and not alone and executor == "local":
            Planner.get()  # spawn the planner now: its start-up overlaps the checks below
        try:
            todo, skipped = _todo(root, config, plan, resume)
            record_run(root, config.to_dict(), config.config_hash, command)
        except BaseException:
            close_planner()
            raise
        bar = progress_bar_of(sum(len(r) for _, r in todo), "episodes", enabled=progress_bar)
        frames_done = [0]

        def tick(episodes: int, frames: int) -> None:
            frames_done[0] += frames
            bar.update(episodes)
            bar.set_postfix_str(f"{frames_done[0] / max(time.perf_counter() - t0, 1e-9):.0f} frames/s", refresh=False)
            if on_progress is not None:
                on_progress(episodes, frames)

        if executor == "ray":
            ex = RayExecutor(config, root, tick, address)
        elif workers == 1 or len(todo) <= 1:
            ex = InlineExecutor(config, root, tick, plan_inline=alone)
        else:
            ex = PoolExecutor(config, root, tick, workers)
        for m in skipped:  # a resumed shard may have landed before its manifest entry
            ex.record(m)
        try:
            manifests = ex.run(todo)
        except BaseException:
            close_planner()
            _clear_temp(root)  # half-written shards of this run: only whole shards stay
            ex.reconcile(plan)  # and every whole one is in the dataset manifest
            raise
        finally:
            bar.close()
            close_planner()
    return _report(root, manifests, skipped, time.perf_counter() - t0)


def _todo(root: Path, config: RolloutConfig, plan: dict[int, range],
          resume: bool) -> tuple[list[tuple[int, range]], list[ShardManifest]]:
    """((shard, episodes) to make, manifests of the finished ones kept)."""
    _clear_temp(root)
    todo, skipped = [], []
    for k, r in sorted(plan.items()):
        if not shard_is_done(root, config, k, r):
            todo.append((k, r))
        elif not resume:
            raise StoreError(f"{root} already holds shard {shard_name(config, k)} of this config; "
                             "pass --resume to finish that run, or choose another --out")
        else:
            skipped.append(ShardManifest.load(layout.shard_dir(root, shard_name(config, k))))
    return todo, skipped


def _report(root: Path, manifests: list[ShardManifest], skipped: list[ShardManifest], seconds: float) -> RunReport:
    totals = {"episodes": 0, "frames": 0, "samples": 0}
    dropped = {"expert_failed": 0, "unsampled": 0}
    for m in manifests:
        for key in totals:
            totals[key] += m.counts[key]
        for key, n in m.counts["dropped"].items():
            dropped[key] = dropped.get(key, 0) + n
    return RunReport(root, [m.shard for m in manifests], [m.shard for m in skipped], totals["episodes"],
                     totals["frames"], totals["samples"], dropped, seconds)


def _clear_temp(root: Path) -> None:
    """Temp shards of dead runs (we hold the lock, so nobody is writing them)."""
    for d in layout.shards_dir(root).glob(f"{layout.TMP_PREFIX}*"):
        shutil.rmtree(d, ignore_errors=True)

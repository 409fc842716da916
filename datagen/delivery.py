"""A slice made to its target: counts planned become counts delivered.

Samples per episode are only known once episodes exist (a learner wanders; some episodes
cannot be sampled), so a slice runs in stages. The first makes 70% of the planned episodes
(a DAgger round, whose learner's episodes are longer than the expert's, half of them, planned
from the round before's measured mean);
each next stage measures what the stages so far delivered (samples per episode, episodes
kept per episode tried) and plans the episodes still missing (80% of them, then 70%, then
all), under further indices and in shards after the last; at most four stages, and a top-up
never larger than the plan. Every
stage is a pure function of the stages before it, so a resumed run makes the same stages.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from datagen.config import RolloutConfig
from datagen.identity import shard_name
from datagen.store import layout
from datagen.store.manifest import ShardManifest

STAGES = 4
FIRST_SHARE = 0.7  # of a slice's planned episodes, before anything is measured
DAGGER_FIRST_SHARE = 0.5
MIDDLE_SHARES = (0.8, 0.7)  # of the missing episodes, rounded down, in the stages before the last


@dataclass
class Delivered:
    samples: int = 0
    episodes: int = 0  # kept
    tried: int = 0  # planned slots, kept or dropped
    shards: int = 0


def cut(start: int, episodes: int, per_shard: int, first_shard: int) -> dict[int, range]:
    """Episodes [start, start + episodes) in shards of at most per_shard, numbered from first_shard."""
    out, k = {}, first_shard
    for lo in range(start, start + episodes, per_shard):
        out[k] = range(lo, min(lo + per_shard, start + episodes))
        k += 1
    return out


def first_stage(config: RolloutConfig, planned_episodes: int, share: float = FIRST_SHARE) -> dict[int, range]:
    return cut(0, max(1, math.floor(share * planned_episodes)), config.episodes_per_shard, 0)


def measure(root: Path, config: RolloutConfig, plan: dict[int, range]) -> Delivered:
    """What the finished shards of `plan` hold (from their manifests)."""
    d = Delivered()
    for k, r in plan.items():
        m = ShardManifest.load(layout.shard_dir(root, shard_name(config, k)))
        d.samples += m.counts["samples"]
        d.episodes += m.counts["episodes"]
        d.tried += len(r)
        d.shards += 1
    return d


def next_stage(config: RolloutConfig, plan: dict[int, range], got: Delivered, target: int,
               planned_episodes: int, mean_hint: float, stage: int) -> dict[int, range]:
    """The episodes still missing for `target`, as shards after the plan's last ({} when the
    target is met to within half an episode). An episode too many cannot be taken back, so
    stages stay under the target until the last: 80% of the missing episodes, then 70%,
    both rounded down, then the last stage all of them, rounded to the nearest."""
    mean = got.samples / got.episodes if got.episodes else mean_hint
    missing = target - got.samples
    if missing <= mean / 2:
        return {}
    kept = got.episodes / got.tried if got.tried else 1.0
    need = missing / mean / max(kept, 0.25)
    n = round(need) if stage == STAGES - 1 else math.floor(MIDDLE_SHARES[stage - 1] * need)
    n = max(1, min(planned_episodes, n))
    start = max(r.stop for r in plan.values())
    return cut(start, n, config.episodes_per_shard, max(plan) + 1)


def make(config: RolloutConfig, root: Path, target: int, planned_episodes: int, mean_hint: float,
         run: Callable[[dict[int, range]], object], first_share: float = FIRST_SHARE) -> Delivered:
    """Run stages of `config` until `target` samples (or STAGES); `run(shards)` makes shards."""
    plan = first_stage(config, planned_episodes, first_share)
    stage = dict(plan)
    for k in range(STAGES):
        run(stage)
        if k == STAGES - 1:
            break
        stage = next_stage(config, plan, measure(root, config, plan), target, planned_episodes, mean_hint, k + 1)
        if not stage:
            break
        plan |= stage
    return measure(root, config, plan)

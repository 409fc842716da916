"""A recipe made: every slice run to its target, DAgger slices round by round, and the
table of what was delivered against what was asked, printed and recorded in the dataset
manifest (key "delivered")."""

from __future__ import annotations

from pathlib import Path

import pyarrow.compute as pc

from datagen import dagger, delivery, runner
from datagen.recipe import Recipe, Slice
from datagen.store.lock import OutputLock
from datagen.store.manifest import record_delivered
from datagen.store.reader import open_dataset


def make(recipe: Recipe, slices: list[Slice], out: Path, workers: int, resume: bool = False, progress: bool = True,
         command: str = "", executor: str = "local", address: str | None = None, say=print) -> list[dict]:
    out = Path(out)
    for s in slices:
        first = delivery.DAGGER_FIRST_SHARE if s.kind == "dagger" else delivery.FIRST_SHARE
        say(f"{s.task} {s.kind}: {s.episodes} episodes planned, the first {first:.0%} then top-ups "
            f"to {s.target_samples:,d} samples" + (f" over {s.rounds} rounds" if s.kind == "dagger" else "")
            + f" (config {s.config.config_hash[:8]})")
        mean = s.planned_samples / max(s.episodes, 1)  # samples an episode, as the recipe measured
        if s.kind == "dagger":
            dagger.run_rounds(s.config, s.config.policy, out, s.rounds, s.shards, workers,
                              eval_episodes=recipe.dagger_eval_episodes, resume=resume, progress=progress,
                              command=command, executor=executor, address=address, train_on=list(s.train_on),
                              target=dagger.Target(s.target_samples, s.episodes // s.rounds, mean))
        else:
            def run(episodes, s=s):
                return runner.run(s.config, 0, out, workers=workers, resume=resume, progress_bar=progress,
                                  command=command, executor=executor, address=address, episodes=episodes)

            delivery.make(s.config, out, s.target_samples, s.episodes, mean, run)
    rows = delivered(out, slices)
    say(table(rows))
    with OutputLock(out):
        record_delivered(out, rows)
    return rows


def delivered(root: Path, slices: list[Slice]) -> list[dict]:
    """Per slice: its target and what its shards hold, by sample kind."""
    ds = open_dataset(root)
    rows = []
    for s in slices:
        hashes = {c.config_hash for c in s.configs}
        kinds: dict[str, int] = {}
        episodes = shards = 0
        for shard in ds.shards(task=s.task):
            if shard.manifest.config_hash in hashes:
                shards += 1
                episodes += shard.manifest.counts["episodes"]
                for kv in pc.value_counts(ds.shard_column(shard, "samples", "kind")).to_pylist():
                    kinds[kv["values"]] = kinds.get(kv["values"], 0) + kv["counts"]
        got = sum(kinds.values())
        rows.append({"task": s.task, "slice": s.kind, "target": s.target_samples, "delivered": got,
                     "diff": (got - s.target_samples) / max(s.target_samples, 1), "episodes": episodes,
                     "shards": shards, "kinds": dict(sorted(kinds.items()))})
    return rows


def table(rows: list[dict]) -> str:
    lines = [f"{'task':10s} {'slice':8s} {'target':>10s} {'delivered':>10s} {'diff':>7s} {'episodes':>9s} "
             f"{'shards':>7s}  samples by kind"]
    for r in rows:
        lines.append(f"{r['task']:10s} {r['slice']:8s} {r['target']:>10,d} {r['delivered']:>10,d} {r['diff']:>+7.1%} "
                     f"{r['episodes']:>9,d} {r['shards']:>7,d}  "
                     + ", ".join(f"{k} {v:,d}" for k, v in r["kinds"].items()))
    return "\n".join(lines)

"""DAgger rounds: a learner in the loop, the expert labelling every state it visits.

Round k (counting from 1) rolls out the slice's episodes with source `dagger-r<k>` and
beta = p ** k through the same runner as ground truth (the policy driver instead of the
expert's), in a part of the world of its own when the slice has one. Before a round whose
learner is datagen's baseline, the baseline is fitted on the ground truth and the rounds
before (`learner.py`); after it, the learner is scored alone on val. Each round's config is
the slice's, derived whole.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from datagen import delivery, learner, policies, runner
from datagen.config import RolloutConfig
from datagen.errors import ConfigError
from datagen.evaluate import evaluate, table
from datagen.store.lock import OutputLock
from datagen.store.manifest import finished_shards, record_dagger_round
from datagen.store.reader import open_dataset


@dataclass(frozen=True)
class Target:
    """What a recipe asks of a DAgger slice: samples over all rounds, and the plan per round."""

    samples: int
    episodes_per_round: int
    mean_frames: float


def eval_config(config: RolloutConfig) -> RolloutConfig:
    """Where a learner is scored: the same settings on the val split, the learner alone."""
    return config.replace(split="val", source="gt", policy="", policy_digest="", dagger_round=0, scene_part=(0, 1))


def ground_truth_of(root: Path, config: RolloutConfig) -> list[str]:
    """The config hashes of the ground truth of config's task and split already under root."""
    if not (Path(root) / "shards").is_dir():
        return []
    return sorted({m.config_hash for _, m in finished_shards(root)
                   if m.task == config.task and m.split == config.split and m.source == "gt"})


def run_rounds(config: RolloutConfig, policy_spec: str, out: Path, rounds: int = 1, shards: int = 2,
               workers: int = 1, retrain: bool = False, eval_episodes: int = 10, resume: bool = False,
               progress: bool = True, command: str = "", say=print, executor: str = "local",
               address: str | None = None, train_on: list[str] | None = None,
               target: Target | None = None) -> list[dict]:
    """Rounds 1..R over `config` (task, split, resolution, ... as given; its DAgger fields are
    set per round). A trained learner learns from `train_on` (default: the ground truth of
    the task under `out`) and the rounds before. Each round makes `shards` shards, or with a
    `target` (a recipe's) its share of the target's samples, in stages."""
    out = Path(out)
    if rounds < 1:
        raise ConfigError(f"--rounds must be >= 1, got {rounds}")
    if policy_spec != learner.TRAINED:
        policies.load(policy_spec, timeout_s=config.policy_timeout_s).close()  # a bad --policy fails before any work
    plan = learner.round_configs(config, rounds, policy_spec, ground_truth_of(out, config) if train_on is None
                                 else train_on, retrain)
    records, mean = [], target.mean_frames if target else 0.0
    for k, (rc, learns_from) in enumerate(plan, start=1):
        if learns_from:
            with OutputLock(out):
                learner.ensure_trained(out, rc, learns_from)
        spec = learner.resolve(rc, out)

        def run(episodes=None, rc=rc):
            return runner.run(rc, shards, out, workers=workers, resume=resume,
                              progress_bar=progress, command=command, executor=executor, address=address,
                              episodes=episodes)

        if target is None:
            report = run()
            made = {"episodes": report.episodes, "frames": report.frames, "dropped": report.dropped}
        else:
            want = round(target.samples / rounds)  # from the round before's measured episode length
            got = delivery.make(rc, out, want, max(1, math.ceil(want / mean)), mean, run, delivery.DAGGER_FIRST_SHARE)
            mean = got.samples / got.episodes if got.episodes else mean
            made = {"episodes": got.episodes, "samples": got.samples, "target": want}
        mix = round_mix(out, rc)
        say(f"round {k}: beta {rc.beta:.3f}, policy {spec}: {made['episodes']} episodes; "
            f"learner took {mix['learner_share']:.0%} of the steps (1 - beta = {1 - rc.beta:.0%}), "
            f"{mix['off_route_share']:.0%} of the states are more than 1 m off the reference route"
            + (f"; dropped {made['dropped']}" if any(made.get("dropped", {}).values()) else ""))
        record = {"round": k, "beta": rc.beta, "policy": spec, "policy_digest": rc.policy_digest,
                  "config_hash": rc.config_hash, **made, **mix}
        if learns_from:
            record["trained_on"] = learns_from
        if eval_episodes > 0:
            record["eval"] = evaluate(spec, eval_config(rc), eval_episodes)
            say(f"round {k} eval on {eval_episodes} val episodes (learner alone):\n{table(record['eval'])}")
        records.append(record)
        with OutputLock(out):
            record_dagger_round(out, record)
    return records


def round_mix(root: Path, config: RolloutConfig) -> dict:
    """Who drove a round's steps, and how far off the reference route its states went."""
    ds = open_dataset(root)
    steps = learned = off = 0
    for shard in ds.shards(task=config.task, source=config.source):
        if shard.manifest.config_hash == config.config_hash:
            for m in ds.shard_metrics(shard):
                steps += m.get("steps", 0)
                learned += m.get("learner_steps", 0)
                off += m.get("off_route_steps", 0)
    return {"steps": steps, "learner_share": learned / max(steps, 1), "off_route_share": off / max(steps, 1)}

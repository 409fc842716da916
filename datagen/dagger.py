"""DAgger rounds: a learner in the loop, the expert labelling every state it visits.

Round k (counting from 1) rolls out the slice's episodes with source `dagger-r<k>` and
beta = p ** k through the same runner as ground truth (the policy driver instead of the
expert's), scores the learner alone on val, and with `retrain` refits the baseline on all
data so far for the next round. Each round's config is the slice's, derived whole.
"""

from __future__ import annotations

from pathlib import Path

from datagen import policies, runner
from datagen.config import RolloutConfig
from datagen.errors import ConfigError
from datagen.evaluate import evaluate, table
from datagen.policies.baseline import BaselinePolicy, train
from datagen.store.lock import OutputLock
from datagen.store.manifest import record_dagger_round


def eval_config(config: RolloutConfig) -> RolloutConfig:
    """Where a learner is scored: the same settings on the val split, the learner alone."""
    return config.replace(split="val", source="gt", policy="", policy_digest="", dagger_round=0)


def run_rounds(config: RolloutConfig, policy_spec: str, out: Path, rounds: int = 1, shards: int = 2,
               workers: int = 1, retrain: bool = False, eval_episodes: int = 10, resume: bool = False,
               progress: bool = True, command: str = "", say=print, executor: str = "local",
               address: str | None = None) -> list[dict]:
    """Rounds 1..R over `config` (task, split, resolution, ... as given; its own DAgger
    fields are set per round)."""
    out = Path(out)
    if rounds < 1:
        raise ConfigError(f"--rounds must be >= 1, got {rounds}")
    policies.load(policy_spec, timeout_s=config.policy_timeout_s).close()  # a bad --policy fails before any work
    current, records = policy_spec, []
    for k in range(1, rounds + 1):
        rc = config.dagger_round_config(k, current, policies.digest(current))
        report = runner.run(rc, shards, out, workers=workers, resume=resume, progress_bar=progress, command=command,
                            executor=executor, address=address)
        say(f"round {k}: beta {rc.beta:.3f}, policy {current}: {report.episodes} episodes, "
            f"{report.frames} frames" + (f", dropped {report.dropped}" if any(report.dropped.values()) else ""))
        record = {"round": k, "beta": rc.beta, "policy": current, "policy_digest": rc.policy_digest,
                  "config_hash": rc.config_hash, "episodes": report.episodes, "frames": report.frames,
                  "dropped": report.dropped}
        if eval_episodes > 0:
            record["eval"] = evaluate(current, eval_config(rc), eval_episodes)
            say(f"round {k} eval on {eval_episodes} val episodes (learner alone):\n{table(record['eval'])}")
        if retrain:
            roots = [out] + [Path(r) for r in _trained_on(current) if Path(r).resolve() != out.resolve()]
            ckpt = train(roots, config.task).save(out / "policies" / f"baseline-r{k}.npz")
            record["retrained"] = str(ckpt)
            current = str(ckpt)
            say(f"round {k}: retrained the baseline on {', '.join(map(str, roots))} -> {ckpt}")
        records.append(record)
        with OutputLock(out):
            record_dagger_round(out, record)
    return records


def _trained_on(spec: str) -> list[str]:
    """The datasets a baseline checkpoint was fitted on (so retraining keeps them)."""
    if not spec.endswith(".npz"):
        return []
    return list(BaselinePolicy.load(spec).meta.get("roots", []))

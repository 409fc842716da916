"""The DAgger learner a run trains itself: datagen's baseline, refit before each round k on
the ground truth and the rounds before k (never later ones), so a resumed run trains what an
uninterrupted one would.

A trained-in-the-run learner is identified by how it is trained (the trainer's format, the
task, the config hashes of the slices it learns from), not by its weights, so the hash of
every round is known before anything runs and `--dry-run` prints it on any machine. Its
checkpoint lives at OUT/policies/baseline-<digest>.npz. A user's policy keeps its own digest.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from datagen import policies
from datagen.config import RolloutConfig
from datagen.errors import ConfigError
from datagen.policies.baseline import FORMAT, fit
from datagen.store.reader import open_dataset

TRAINED = "baseline"  # the --policy / dagger_policy value: datagen's baseline, trained in the run
POLICIES_DIR = "policies"


def identity(task: str, train_on: list[str]) -> str:
    """The digest of a learner trained by this datagen on the shards of these configs."""
    text = json.dumps({"trainer": FORMAT, "task": task, "train_on": sorted(train_on)}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def checkpoint(root: Path, digest: str) -> Path:
    return Path(root) / POLICIES_DIR / f"baseline-{digest}.npz"


def resolve(config: RolloutConfig, root: Path) -> str:
    """The --policy value that loads the learner of `config` (a trained one from its checkpoint)."""
    return str(checkpoint(root, config.policy_digest)) if config.policy == TRAINED else config.policy


def round_configs(config: RolloutConfig, rounds: int, policy: str, train_on: list[str],
                  retrain: bool = False) -> list[tuple[RolloutConfig, list[str]]]:
    """(config, what its learner trains on) for rounds 1..R of a slice. Round 1's learner is
    `policy`; later rounds keep it, or with `retrain` (or a trained `policy`) are the
    baseline refit on `train_on` plus every round before."""
    out, seen = [], list(train_on)
    for k in range(1, rounds + 1):
        learner = TRAINED if (policy == TRAINED or (retrain and k > 1)) else policy
        if learner == TRAINED and not seen:
            raise ConfigError(f"the baseline learner of round {k} has nothing to train on: make ground truth of "
                              f"task {config.task} first (datagen rollout), or give a policy of your own")
        digest = identity(config.task, seen) if learner == TRAINED else policies.digest(learner)
        c = config.dagger_round_config(k, learner, digest)
        out.append((c, list(seen) if learner == TRAINED else []))
        seen.append(c.config_hash)
    return out


def ensure_trained(root: Path, config: RolloutConfig, train_on: list[str]) -> Path | None:
    """Train (once) the learner of a round on the finished shards of `train_on` under root."""
    if config.policy != TRAINED:
        return None
    path = checkpoint(root, config.policy_digest)
    if path.exists():
        return path
    wanted = set(train_on)
    ds = open_dataset(root)
    shards = [s for s in ds.shards(task=config.task) if s.manifest.config_hash in wanted]
    episodes = (ep for shard in shards for ep in ds.shard_episodes(shard, ("nav",)))
    policy = fit(episodes, sum(s.manifest.counts.get("episodes", 0) for s in shards),
                 meta={"task": config.task, "train_on": sorted(wanted), "digest": config.policy_digest})
    return policy.save(path)

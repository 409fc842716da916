"""`datagen eval`: the learner alone (beta 0, no expert takeover) on held-out episodes of a
split, scored as VLN-CE scores: SR, OS (oracle success), SPL, NE (navigation error: final
distance to the goal point or the nearest instance), TL (trajectory length). It runs the
same shard loop as a rollout and writes nothing."""

from __future__ import annotations

import numpy as np
from datagen.config import RolloutConfig
from datagen.drivers import PolicyDriver
from datagen.policies import load
from datagen.progress import bar as progress_bar
from datagen.shard import drive_episodes

EVAL_SOURCE = "eval"
KEYS = ("episodes", "SR", "OS", "SPL", "NE", "TL", "steps")


def evaluate(policy_spec: str, config: RolloutConfig, episodes: int = 20, progress: bool = False) -> dict:
    """Score `policy_spec` on episodes 0..N-1 of `config` (its split, seed, resolution, ...)."""
    policy = load(policy_spec, timeout_s=config.policy_timeout_s)
    rows, dropped = [], {"expert_failed": 0, "unsampled": 0, "policy_failed": 0}
    driver = PolicyDriver(config, policy, 0.0, EVAL_SOURCE, takeover=False, render_frames=policy.needs_frames)
    with driver, progress_bar(episodes, "eval", enabled=progress) as bar:
        for _, traj, why in drive_episodes(config, driver, range(episodes), plan_inline=True):
            bar.update(1)
            if traj is None:
                dropped[why.partition(": ")[0]] += 1
                continue
            rows.append(traj.plan.metrics | {"success": traj.plan.success})
    return summarize(rows) | {"policy": policy_spec, "task": config.task, "split": config.split, "dropped": dropped}


def summarize(rows: list[dict]) -> dict:
    if not rows:
        return {"episodes": 0}
    mean = lambda k: round(float(np.mean([r[k] for r in rows])), 4)  # noqa: E731
    return {"episodes": len(rows), "SR": mean("success"), "OS": mean("oracle_success"), "SPL": mean("spl"),
            "NE": mean("distance_to_goal"), "TL": mean("path_length"), "steps": mean("steps")}


def table(result: dict) -> str:
    head = "  ".join(f"{k:>8s}" for k in KEYS)
    vals = "  ".join(f"{result.get(k, float('nan')):>8.3f}" if k != "episodes" else f"{result.get(k, 0):>8d}"
                     for k in KEYS)
    return f"{head}\n{vals}"

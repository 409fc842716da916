"""Mean frames per episode of each task's expert (planned, not rendered), the figures a
recipe turns sample targets into episodes with. Usage: python bench/episode_lengths.py [--episodes 40]"""

from __future__ import annotations

import argparse

import numpy as np

from datagen.config import RolloutConfig
from datagen.episode import SceneContext
from datagen.identity import scene_seed
from datagen.planning import plan_one
from datagen.world import scenegen


def mean_frames(task: str, n: int) -> float:
    config = RolloutConfig(task=task, split="train", episodes_per_scene=8)
    lengths, ctx = [], None
    for i in range(n):
        seed = scene_seed(config, i)
        if ctx is None or ctx.spec.seed != seed:
            ctx = SceneContext.build(scenegen.generate(seed))
        plan, _ = plan_one(config, ctx, i)
        if plan is not None:
            lengths.append(len(plan.poses))
    return float(np.mean(lengths))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--episodes", type=int, default=40)
    args = ap.parse_args()
    for task in ("vln", "objectnav", "eqa", "follow"):
        print(f"{task}_mean_frames = {mean_frames(task, args.episodes):.1f}")


if __name__ == "__main__":
    main()

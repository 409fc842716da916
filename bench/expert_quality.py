"""Expert quality per task over N planned val episodes (no rendering: experts plan on the navmap).

Follow: SR, following rate, collisions. ObjectNav: SR, SPL and mean path-length ratio (path / shortest geodesic to the nearest
instance) for the frontier explorer and for the straight-line expert; EQA: SR and the
question-type and answer distributions. Usage: python bench/expert_quality.py [--episodes 100] [--task follow]
"""

from __future__ import annotations

import argparse
import collections
import json

import numpy as np

from datagen.config import RolloutConfig
from datagen.episode import SceneContext
from datagen.identity import scene_seed
from datagen.planning import plan_one
from datagen.world import scenegen


def run(task: str, n: int, expert: str = "default"):
    config = RolloutConfig(task=task, split="val", expert=expert, episodes_per_scene=4)
    plans, unsampled, ctxs = [], 0, {}
    for i in range(n):
        seed = scene_seed(config, i)
        if seed not in ctxs:
            ctxs = {seed: SceneContext.build(scenegen.generate(seed))}
        plan, why = plan_one(config, ctxs[seed], i, keep_failures=True)
        if plan is None:
            unsampled += 1
        else:
            plans.append(plan)
    return plans, unsampled


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--task", choices=("all", "objectnav", "follow", "eqa"), default="all")
    args = ap.parse_args()
    if args.task in ("all", "objectnav"):
        objectnav(args.episodes)
    if args.task in ("all", "follow"):
        follow(args.episodes)
    if args.task in ("all", "eqa"):
        eqa(args.episodes)


def objectnav(n: int) -> None:
    for expert in ("default", "shortest"):
        plans, unsampled = run("objectnav", n, expert)
        ok = [p for p in plans if p.success]
        print(f"objectnav expert={expert:8s}: {len(plans)} episodes ({unsampled} unsampled), "
              f"SR {np.mean([p.success for p in plans]):.3f}, SPL {np.mean([p.metrics['spl'] for p in plans]):.3f}, "
              f"path/shortest {np.mean([p.metrics['path_ratio'] for p in ok]):.2f}, "
              f"steps {np.mean([p.metrics['steps'] for p in plans]):.0f}")


def follow(n: int) -> None:
    plans, unsampled = run("follow", n)
    m = [p.metrics for p in plans]
    print(f"follow: {len(plans)} episodes ({unsampled} unsampled), SR {np.mean([p.success for p in plans]):.3f}, "
          f"FR {np.mean([x['following_rate'] for x in m]):.3f}, robot-caused collisions "
          f"{sum(x['robot_collisions'] for x in m)}, human-caused contacts {sum(x['human_collisions'] for x in m)}")


def eqa(n: int) -> None:
    plans, unsampled = run("eqa", n)
    types = collections.Counter(p.goal["question_type"] for p in plans)
    answers = collections.defaultdict(collections.Counter)
    for p in plans:
        answers[p.goal["question_type"]][p.answer] += 1
    print(f"eqa: {len(plans)} episodes ({unsampled} unsampled), SR {np.mean([p.success for p in plans]):.3f}")
    print("  question types:", json.dumps(dict(types)))
    for kind, c in answers.items():
        top, count = c.most_common(1)[0]
        print(f"  {kind}: {dict(c.most_common())}  (top answer {top}: {count / sum(c.values()):.0%})")


if __name__ == "__main__":
    main()

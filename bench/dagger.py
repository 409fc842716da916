"""DAgger relabeling cost: milliseconds per visited state for the expert's next 4 actions,
beside the bare renderer's milliseconds per frame at 224x224 on the same machine and run.

Relabeling must cost well under a frame (target: < 5 ms a step) so DAgger runs at the
renderer's speed. The learner here is a random policy (it wanders off the route, which is
where relabeling is dearest), the expert taking steps with beta 0.5.
Usage: python bench/dagger.py [--episodes 20]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("LP_NUM_THREADS", "0")

import numpy as np  # noqa: E402

from datagen.config import RolloutConfig  # noqa: E402
from datagen.episode import SceneContext  # noqa: E402
from datagen.policies import Policy  # noqa: E402
from datagen.identity import scene_seed  # noqa: E402
from datagen.drivers import PolicyDriver  # noqa: E402
from datagen.planning import Scene, plan_one  # noqa: E402
from datagen.world import scenegen  # noqa: E402
from datagen.world.sim import Sim  # noqa: E402
from experts import dagger as relabel  # noqa: E402


class RandomPolicy(Policy):
    needs_frames = False

    def __init__(self):
        self.rng = np.random.default_rng(0)

    def act(self, frame, instruction):
        return [int(a) for a in self.rng.choice([1, 1, 2, 3], size=4)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--episodes", type=int, default=20)
    args = ap.parse_args()
    config = RolloutConfig(task="vln", split="train", episodes_per_scene=4, max_steps=300, source="dagger-r1")
    spent, states = [0.0], [0]
    original = relabel.Relabeler.label

    def timed(self, pose, n):
        t0 = time.perf_counter()
        out = original(self, pose, n)
        spent[0] += time.perf_counter() - t0
        states[0] += 1
        return out

    relabel.Relabeler.label = timed
    ctx, policy = None, RandomPolicy()
    driver = PolicyDriver(config, policy, 0.5, config.source, render_frames=False)
    for i in range(args.episodes):
        seed = scene_seed(config, i)
        if ctx is None or ctx.spec.seed != seed:
            ctx = SceneContext.build(scenegen.generate(seed))
        gt, _ = plan_one(config, ctx, i)
        if gt is not None:
            driver.drive(Scene(ctx.spec, ctx), None, gt)
    label_ms = 1e3 * spent[0] / max(states[0], 1)
    sim = Sim(ctx.spec, 224, 224)
    pose = gt.poses[0]
    sim.render(pose, 1.0)
    t0 = time.perf_counter()
    for k in range(50):
        sim.render((pose[0], pose[1], pose[2] + 0.1 * k), 1.0)
    frame_ms = 1e3 * (time.perf_counter() - t0) / 50
    sim.close()
    print(f"relabeling: {label_ms:.2f} ms a state over {states[0]} states ({args.episodes} episodes); "
          f"bare render 224x224: {frame_ms:.2f} ms a frame; relabel / render = {label_ms / frame_ms:.2f}")
    print(f"target < 5 ms a step: {'met' if label_ms < 5 else 'NOT met'}")


if __name__ == "__main__":
    main()

"""The one shard loop: plan a range of episodes, drive each with a driver (the expert, or a
learner with the expert relabeling), and hand back trajectories. `run_shard` writes them
whole as one shard; `datagen eval` scores them and writes nothing.

A shard is a pure function of (config, shard index): written to a temp directory, manifest
last, renamed into place. Consecutive episodes share a scene, so scene generation,
compilation, the renderer and distance fields are reused within a shard.
"""

from __future__ import annotations

import contextlib
import os
import platform
from pathlib import Path

import cv2
import mujoco

from datagen import learner, rollout
from datagen.config import RolloutConfig
from datagen.drivers import Driver, ExpertDriver, PolicyDriver
from datagen.identity import shard_episodes, shard_name
from datagen.planning import planned
from datagen.policies import PolicyError, load
from datagen.store import layout
from datagen.store.manifest import ShardManifest
from datagen.store.mcap_sink import McapSink
from datagen.store.parquet_sink import ShardWriter
from datagen.tasks import get_task
from datagen.world import markup
from datagen.world.navmap import occupancy
from datagen.world.sim import Sim

MAX_FAILURES_KEPT = 20  # policy failure messages recorded per shard


def drive_episodes(config: RolloutConfig, driver: Driver, episodes: range, plan_inline: bool = False,
                   ahead: range | None = None):
    """(scene, trajectory or None, reason) for each episode in order; a renderer per scene
    when the driver needs frames. Reasons: "unsampled", "expert_failed", or "policy_failed: ..."."""
    humans = get_task(config.task).needs_humans
    sim, current = None, None
    try:
        for scene, plan, why in planned(config, episodes, plan_inline, ahead):
            if plan is None:
                yield scene, None, why
                continue
            if driver.needs_frames and scene is not current:
                if sim is not None:
                    sim.close()
                sim, current = Sim(scene.spec, config.width, config.height, config.hfov_deg, humans=humans), scene
            try:
                traj = driver.drive(scene, sim, plan)
            except PolicyError as e:
                yield scene, None, f"policy_failed: {plan.episode_id}: {e}"
                continue
            yield scene, traj, None
    finally:
        if sim is not None:
            sim.close()


def make_driver(config: RolloutConfig, root: Path) -> Driver:
    """The expert for ground truth; for DAgger the learner the config names (a learner
    trained in the run from its checkpoint under root), at its beta."""
    if not config.policy:
        return ExpertDriver(config)
    policy = load(learner.resolve(config, root), timeout_s=config.policy_timeout_s)
    return PolicyDriver(config, policy, config.beta, config.source)


def run_shard(config: RolloutConfig, shard: int, root: Path, progress=None, plan_inline: bool = False,
              then: range | None = None, episodes: range | None = None) -> ShardManifest:
    """Write shard `shard` of `config` (its `episodes`, by default shard k's E of them) under
    `root` and return its manifest. `then`: the episodes this process makes next, which the
    planner starts on ahead of time."""
    episodes = shard_episodes(config, shard) if episodes is None else episodes
    ahead = then
    header = ShardManifest(
        shard=str(shard_name(config, shard)), config_hash=config.config_hash, config=config.to_dict(),
        task=config.task, source=config.source, split=config.split, shard_index=shard,
        episodes_range=(episodes.start, episodes.stop), seed=config.seed, renderer=renderer_stack(),
        dagger={"round": config.dagger_round, "beta": config.beta, "beta_p": config.beta_p, "policy": config.policy,
                "policy_digest": config.policy_digest} if config.policy else None)
    task = get_task(config.task)
    with make_driver(config, root) as driver, ShardWriter(root, shard_name(config, shard), header) as writer:
        dropped = {"expert_failed": 0, "unsampled": 0} | {k: 0 for k in driver.dropped_kinds}
        scenes, failures, markup_of = [], [], {}
        with _mcap(config, writer) as mcap:  # closed before the shard is finished
            for scene, traj, why in drive_episodes(config, driver, episodes, plan_inline, ahead):
                if traj is None:
                    kind, _, message = why.partition(": ")
                    dropped[kind] += 1
                    if message:
                        failures.append(message)
                    if progress:
                        progress(1, 0)
                    continue
                if not scenes or scenes[-1] is not scene:
                    scenes.append(scene)
                rows = rollout.episode_rows(traj)
                writer.add_episode(*rows)
                if mcap is not None:
                    if scene not in markup_of:
                        markup_of = {scene: (markup.scene_entities(scene.spec), occupancy_of(scene.spec))}
                    entities, occ = markup_of[scene]
                    plan = traj.plan
                    mcap.add_episode(rows[0], rows[1], [plan.label(t) for t in range(len(plan.poses))], entities, occ,
                                     task.moving_entities(plan.goal))
                if progress:
                    progress(1, len(traj.jpegs))
        counts = {"dropped": dropped, "scenes": [s.spec.seed for s in scenes]}
        if driver.dropped_kinds:
            counts["policy_failures"] = failures[:MAX_FAILURES_KEPT]
        return writer.finish(counts)


def _mcap(config: RolloutConfig, writer: ShardWriter):
    """The MCAP sink of a shard when the config asks for one, else a do-nothing context."""
    if not config.mcap:
        return contextlib.nullcontext(None)
    return McapSink(writer.path(layout.MCAP_FILE))


def occupancy_of(spec) -> tuple:
    """(occupancy grid, x0, y0, cell) of a scene, as the MCAP sink logs it."""
    occ, frame = occupancy(spec)
    return occ, frame.x0, frame.y0, frame.cell


def renderer_stack() -> dict:
    """What decides the pixels: same stack, same pixels."""
    return {"mujoco": mujoco.__version__, "gl": os.environ.get("MUJOCO_GL", ""), "opencv": cv2.__version__,
            "python": platform.python_version(), "machine": platform.machine()}


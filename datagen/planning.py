"""Planning episodes on the navmap, ahead of the renderer.

Planning needs no pixels, so an episode whose expert fails is known (and dropped) before a
frame is drawn. It runs in a helper process beside each rendering process (numpy and Python
on one core, MuJoCo and llvmpipe on the other; a thread would fight the renderer for the
GIL), which goes on to the next shard's episodes while these render. When every core
already renders, a helper would only add a process per core: planning then runs inline
(2 workers on 2 cores: 485 -> 540 frames/s). Results never depend on where planning runs:
each episode's randomness is its own.
"""

from __future__ import annotations

import multiprocessing as mp
import queue

from datagen.config import RolloutConfig
from datagen.episode import EpisodePlan, InstructionText, SceneContext
from datagen.errors import EpisodeSamplingError
from datagen.identity import episode_id, episode_rng, lowlevel_rng, scene_radius, scene_seed
from datagen.language import lowlevel
from datagen.tasks import get_task, load_plugins, plugin_modules
from datagen.world import scenegen
from datagen.world.embodiment import Embodiment
from datagen.world.spec import SceneSpec

SAMPLING_ATTEMPTS = 5


def plan_one(config: RolloutConfig, ctx: SceneContext, index: int,
             keep_failures: bool = False) -> tuple[EpisodePlan | None, str | None]:
    """Plan episode `index` on its scene: (plan, None), or (None, why) if it cannot be made.

    An episode whose expert fails is dropped ("expert_failed") unless `keep_failures`,
    which benchmarks use to measure the expert."""
    task = get_task(config.task)
    meta = {"episode_id": episode_id(config, index), "source": config.source, "split": config.split, "index": index,
            "seed": config.seed, "params": dict(config.task_params)}
    for attempt in range(SAMPLING_ATTEMPTS):
        rng = episode_rng(config, index, attempt)
        emb = Embodiment.sample(rng, config.width, config.height, config.camera_height_m, config.radius_m,
                                config.hfov_deg)
        try:
            plan = task.plan_episode(ctx, rng, meta, emb, config.max_steps, config.expert)
        except EpisodeSamplingError:
            continue
        if plan.success and task.makes_lowlevel and not config.policy:
            attach_lowlevel(plan, config, index)
        return (plan, None) if plan.success or keep_failures else (None, "expert_failed")
    return None, "unsampled"


def attach_lowlevel(plan: EpisodePlan, config: RolloutConfig, index: int) -> None:
    """Cut low-level windows from a planned expert episode: its instructions and windows."""
    windows = lowlevel.cut(plan.episode_id, plan.actions, lowlevel_rng(config.seed, config.split, index),
                           config.lowlevel_share)
    plan.instructions.extend(InstructionText(w.instruction_id, "lowlevel", "lowlevel", w.text) for w in windows)
    plan.extra["lowlevel"] = windows


def scene_context(config: RolloutConfig, index: int, scene: dict) -> tuple[SceneContext, bool]:
    """(context, changed): the scene of episode `index`, kept in `scene` between episodes."""
    key = (scene_seed(config, index), scene_radius(config))
    changed = scene.get("key") != key
    if changed:
        scene.update(key=key, ctx=SceneContext.build(scenegen.generate(key[0], max_radius=key[1])))
    return scene["ctx"], changed


class Scene:
    """The scene episodes run in, as the rendering side sees it: its spec, and its navmap
    context built only if a driver asks (a learner's relabeler does; rendering does not)."""

    def __init__(self, spec: SceneSpec, ctx: SceneContext | None = None):
        self.spec, self._ctx = spec, ctx

    @property
    def ctx(self) -> SceneContext:
        if self._ctx is None:
            self._ctx = SceneContext.build(self.spec)
        return self._ctx


def planned(config: RolloutConfig, episodes: range, inline: bool = False, ahead: range | None = None):
    """(scene, plan or None, reason) for each episode, in order, planned in the helper
    process (which then starts on `ahead`) or, with `inline`, here. Consecutive episodes
    of one scene get the same `Scene` object."""
    if inline:
        memo: dict = {}
        scene = None
        for index in episodes:
            ctx, changed = scene_context(config, index, memo)
            if changed or scene is None:
                scene = Scene(ctx.spec, ctx)
            yield (scene, *plan_one(config, ctx, index))
        return
    planner = Planner.get()
    scene = None
    try:
        for spec, plan, why in planner.plan(config, episodes, ahead):
            if spec is not None:  # the planner sends a scene once, with its first episode
                scene = Scene(spec)
            yield scene, plan, why
    except BaseException:
        Planner.close()  # it may hold work for episodes nobody will read
        raise


class Planner:
    """One daemon helper process per rendering process; it plans episodes in order."""

    _current: "Planner | None" = None

    def __init__(self):
        ctx = mp.get_context("spawn")
        self.inbox, self.outbox = ctx.Queue(), ctx.Queue()
        self.proc = ctx.Process(target=_planner_main, args=(self.inbox, self.outbox, plugin_modules()),
                                daemon=True, name="planner")
        self.proc.start()
        self.queued: set[tuple[str, int]] = set()  # (config hash, episode) asked for, not yet read

    @classmethod
    def get(cls) -> "Planner":
        if cls._current is None or not cls._current.proc.is_alive():
            cls._current = cls()
        return cls._current

    @classmethod
    def close(cls) -> None:
        p, cls._current = cls._current, None
        if p is not None:
            p.inbox.put(None)
            p.proc.join(timeout=5)
            if p.proc.is_alive():
                p.proc.terminate()

    def _ask(self, config: RolloutConfig, episodes: range) -> None:
        for index in episodes:
            if (config.config_hash, index) not in self.queued:
                self.queued.add((config.config_hash, index))
                self.inbox.put((config, index, index == episodes.start))

    def plan(self, config: RolloutConfig, episodes: range, ahead: range | None = None):
        self._ask(config, episodes)
        if ahead is not None:
            self._ask(config, ahead)
        for index in episodes:
            while True:  # answers come in the order asked; skip any nobody reads any more
                try:
                    item = self.outbox.get(timeout=1.0)
                except queue.Empty:
                    if not self.proc.is_alive():
                        raise RuntimeError(f"the planner process died (exit code {self.proc.exitcode})") from None
                    continue
                if isinstance(item, BaseException):
                    raise item
                key, result = item
                self.queued.discard(key)
                if key == (config.config_hash, index):
                    break
            yield result


def close_planner() -> None:
    Planner.close()


def _planner_main(inbox, outbox, plugins) -> None:
    """The planner process: keeps the current scene's context between episodes."""
    load_plugins(plugins)
    scene: dict = {}
    while (job := inbox.get()) is not None:
        config, index, first = job
        try:
            ctx, changed = scene_context(config, index, scene)
            outbox.put(((config.config_hash, index), (ctx.spec if changed or first else None,
                                                      *plan_one(config, ctx, index))))
        except Exception as e:  # handed to the renderer, raised there
            outbox.put(e)

"""ObjectNav: "Search for a chair." Find any instance of a category, starting where none is in view.

Episode: a category present in the scene (chair, couch, tv, toilet, bed, plant), a start
from which no instance is visible (walls-only line of sight at any range inside a 100 degree
view, so furniture hiding it does not count as hiding), and the frontier-exploration
expert (`--expert shortest`: straight to the nearest instance, for comparison). Success:
STOP within 1 m of an instance's footprint in at most 500 steps. Only successful episodes
are kept (the runner drops failures and counts them).
"""

from __future__ import annotations

import numpy as np

from datagen.episode import EpisodePlan, InstructionText, SceneContext
from datagen.errors import EpisodeSamplingError
from datagen.language import lexicon
from datagen.language.words import article
from datagen.tasks.base import Relabeling, Task
from datagen.tasks.common import main_component, path_length, random_start, spl
from datagen.world.embodiment import Embodiment
from datagen.world.spec import OBJECTNAV_CATEGORIES
from experts import visibility
from experts.dagger import ObjectRelabeler
from experts.explorer import APPROACH_M, FrontierExplorer, shortest_to_instance

NAME = "objectnav"
SUCCESS_M = 1.0
START_ATTEMPTS = 40
MIN_START_M = 2.5  # geodesic distance from the start to the nearest instance's STOP region


def instruction(category: str) -> str:
    return f"Search for {article(category)} {category}."


def plan_episode(ctx: SceneContext, rng: np.random.Generator, meta: dict, embodiment: Embodiment,
                 max_steps: int, expert: str) -> EpisodePlan:
    spec = ctx.spec
    present = [c for c in OBJECTNAV_CATEGORIES if spec.objects_of(c)]
    if not present:
        raise EpisodeSamplingError("no ObjectNav category in this scene")
    category = present[int(rng.integers(len(present)))]
    instances = spec.objects_of(category)
    navmap = ctx.navmap(embodiment.radius)
    reachable = main_component(navmap)
    reachable_instances = [o for o in instances if (navmap.object_goal(o, APPROACH_M) & reachable).any()]
    if not reachable_instances:
        raise EpisodeSamplingError(f"no reachable {category}")
    region = np.zeros(navmap.frame.shape, bool)
    for o in reachable_instances:
        region |= navmap.object_goal(o, APPROACH_M)
    to_target = navmap.geodesic_field(region, ("objects", tuple(o.id for o in reachable_instances), APPROACH_M))
    for _ in range(START_ATTEMPTS):
        start = random_start(navmap, reachable, rng)
        if navmap.distance(to_target, start.x, start.y) < MIN_START_M:
            continue
        if not any(visibility.object_visible(navmap, start, o, 100.0, 50.0, walls_only=True) for o in instances):
            break
    else:
        raise EpisodeSamplingError(f"every start sees a {category} or is too close to one")
    if expert == "shortest":
        actions, poses, stopped, target = shortest_to_instance(navmap, reachable_instances, start, max_steps)
        explored = 0
    else:
        explorer = FrontierExplorer(navmap, reachable, reachable_instances, category, hfov_deg=embodiment.hfov_deg)
        actions, poses, stopped, target, explored = explorer.plan(start, max_steps)
    final = poses[-1]
    dist = min(o.distance_to(final.x, final.y) for o in instances)
    success = bool(stopped and dist <= SUCCESS_M)
    shortest = navmap.distance(to_target, start.x, start.y)
    path = path_length(poses)
    eid = meta["episode_id"]
    return EpisodePlan(
        episode_id=eid, task=NAME, source=meta["source"], split=meta["split"], index=meta["index"],
        scene_seed=spec.seed, embodiment=embodiment, actions=actions, poses=poses,
        instructions=[InstructionText(f"{eid}-gen", "generated", "objectnav", instruction(category), (target,) if target else ())],
        goal={"type": "object", "category": category, "instances": [o.id for o in instances], "reached": target,
              "success_radius_m": SUCCESS_M},
        success=success,
        metrics={"path_length": path, "geodesic_distance": shortest, "spl": spl(success, shortest, path),
                 "distance_to_goal": dist, "path_ratio": path / max(shortest, 1e-9), "steps": len(actions),
                 "explore_steps": explored, "stopped": stopped},
        expert="frontier-explorer" if expert != "shortest" else "shortest-path",
    )


class ObjectNavTask(Task):
    name = NAME
    success_m = SUCCESS_M
    experts = ("shortest",)  # besides the default frontier explorer
    has_relabeler = True
    mean_frames = 60.7

    def plan_episode(self, ctx, rng, meta, embodiment, max_steps, expert):
        return plan_episode(ctx, rng, meta, embodiment, max_steps, expert)

    def relabeling(self, ctx: SceneContext, gt: EpisodePlan) -> Relabeling:
        """The shortest way to the nearest instance; success within 1 m of any instance."""
        navmap = ctx.navmap(gt.embodiment.radius)
        instances = [o for o in ctx.spec.objects if o.id in set(gt.goal["instances"])]
        return Relabeling(ObjectRelabeler(navmap, instances, gt.poses, APPROACH_M),
                          lambda p: min(o.distance_to(p[0], p[1]) for o in instances), SUCCESS_M,
                          float(gt.metrics["geodesic_distance"]))

    def rephrase(self, rng, text, style):
        return lexicon.rephrase_search(rng, text)


TASK = ObjectNavTask()

"""VLN: follow a route through 2-5 landmarks across rooms, described in R2R or RxR style.

Episode: a start pose, landmarks chained so that each leg is about 1.5-9 m of geodesic
distance (R2R routes 5-20 m, RxR 10-40 m, exactly), a viewpoint in front of each landmark,
and the route follower reaching them in turn. Success: STOP within 3 m of the goal (the last viewpoint)
in at most 500 steps. SPL is measured against the reference path through the landmarks
(the path the instruction describes); `geodesic_distance` is the straight start-to-goal
geodesic as in R2R.
"""

from __future__ import annotations

import math

import numpy as np

from datagen.episode import EpisodePlan, InstructionText, SceneContext
from datagen.errors import ConfigError, EpisodeSamplingError
from datagen.language import route
from datagen.language.referring import landmarks
from datagen.world.actions import Pose
from datagen.world.navmap import NavMap
from datagen.tasks.base import Relabeling, SliceSpec, Task
from datagen.tasks.common import main_component, random_start, view_cells, viewpoint
from datagen.world.embodiment import Embodiment
from experts.dagger import Relabeler
from experts.geodesic import RouteFollower, Waypoint

NAME = "vln"
SUCCESS_M = 3.0
STYLES = {"r2r": ((2, 3), (5.0, 20.0)), "rxr": ((3, 5), (10.0, 40.0))}
RXR_SHARE = 0.3
LEG_M = (1.5, 9.0)
OUTWARD_M = 1.0  # each landmark at least this much farther (geodesically) from the start than the last
ATTEMPTS = 30
RXR_ATTEMPTS = 8
ROUTE_RADIUS_M = 0.1  # routes are picked on this robot's map (or the episode's, if smaller)


def _views(ctx: SceneContext, navmap: NavMap, reachable) -> tuple[dict, dict]:
    """Every landmark's reference and viewpoint for this robot radius (once per episode)."""
    if "landmarks" not in ctx.cache:  # references and candidate cells depend on the scene only
        refs = landmarks(ctx.spec)
        ctx.cache["landmarks"] = refs, {oid: view_cells(navmap, ctx.spec.object(oid)) for oid in refs}
    refs, cells = ctx.cache["landmarks"]
    views = {}
    for oid in refs:
        v = viewpoint(navmap, ctx.spec.object(oid), reachable, cells[oid])
        if v is not None:
            views[oid] = v
    return refs, views


def _route_map(ctx: SceneContext, radius: float) -> tuple[NavMap, dict]:
    """The map routes are picked on, and a geodesic field to each landmark's viewpoint on it:
    the smallest robot's map at twice the cell size, so a scene's episodes share it and
    picking a route marches nothing. Its distances are approximate (a larger robot may have
    to go round); the chosen route is measured on the episode's own map before it is kept."""
    r = min(ROUTE_RADIUS_M, radius)
    key = ("route-map", round(r, 4))
    if key not in ctx.cache:
        navmap = ctx.navmap(r)
        coarse = navmap.coarse()
        _, views = _views(ctx, navmap, main_component(navmap))
        ctx.cache[key] = coarse, {oid: coarse.geodesic_field(coarse.point_goal(*v), ("view", oid))
                                  for oid, v in views.items()}
    return ctx.cache[key]


def _chain(ctx: SceneContext, route_map: tuple[NavMap, dict], start: Pose, start_room, rng, style: str,
           views: dict):
    """Landmarks for a route from `start`, each leg 1.5-9 m and each landmark farther from
    the start than the last, on the route map's approximate distances."""
    (n_lo, n_hi), (len_lo, len_hi) = STYLES[style]
    n = int(rng.integers(n_lo, n_hi + 1))
    coarse, fields = route_map
    ids_all = sorted(o for o in views if o in fields)
    cur, cur_room, chosen, total = (start.x, start.y), start_room, [], 0.0
    from_start, progress = None, 0.0
    for _ in range(n):
        dists = [coarse.distance(fields[o], *cur) for o in ids_all]
        if from_start is None:
            from_start = dists  # routes lead away from the start, as R2R paths do, never back
        options, weights = [], []
        for k, oid in enumerate(ids_all):
            d = dists[k]
            if oid in chosen or from_start[k] < progress + OUTWARD_M:
                continue
            if LEG_M[0] <= d <= LEG_M[1]:
                options.append((oid, d))
                weights.append(3.0 if ctx.spec.object(oid).room != cur_room else 1.0)
        if not options:
            return None
        w = np.array(weights) / sum(weights)
        oid, d = options[int(rng.choice(len(options), p=w))]
        progress = from_start[ids_all.index(oid)]
        chosen.append(oid)
        total += d
        cur, cur_room = views[oid], ctx.spec.object(oid).room
    if not len_lo <= total <= len_hi:
        return None
    return chosen


def plan_episode(ctx: SceneContext, rng: np.random.Generator, meta: dict, embodiment: Embodiment,
                 max_steps: int) -> EpisodePlan:
    """Sample and solve one VLN episode on the navmap (nothing rendered)."""
    navmap = ctx.navmap(embodiment.radius)
    reachable = main_component(navmap)
    refs, views = _views(ctx, navmap, reachable)
    route_map = _route_map(ctx, embodiment.radius)
    wanted = "rxr" if rng.random() < RXR_SHARE else "r2r"
    for attempt in range(ATTEMPTS):
        style = wanted if attempt < RXR_ATTEMPTS else "r2r"  # a small apartment may hold no RxR route
        start = random_start(navmap, reachable, rng)
        chosen = _chain(ctx, route_map, start, navmap.room_at(start.x, start.y), rng, style, views)
        if chosen is None:
            continue
        follower = RouteFollower(navmap, [Waypoint(*views[o], 0.6, o) for o in chosen])
        ref_len = follower.reference_length(start)
        if STYLES[style][1][0] <= ref_len <= STYLES[style][1][1]:
            break
    else:
        raise EpisodeSamplingError(f"no route found in scene {ctx.spec.seed}")
    spots = [views[o] for o in chosen]
    actions, poses, legs, stopped = follower.plan(start, max_steps)
    gx, gy = spots[-1]
    final = poses[-1]
    goal_dist = math.hypot(final.x - gx, final.y - gy)
    success = stopped and goal_dist <= SUCCESS_M
    path = sum(math.hypot(b.x - a.x, b.y - a.y) for a, b in zip(poses, poses[1:]))
    geo = navmap.distance(follower.fields[-1], start.x, start.y)
    legs_text = route.cut_legs(navmap, poses, actions, legs, [refs[o] for o in chosen], refs)
    instr = route.describe(rng, style, legs_text)
    eid = meta["episode_id"]
    return EpisodePlan(
        episode_id=eid, task=NAME, source=meta["source"], split=meta["split"], index=meta["index"],
        scene_seed=ctx.spec.seed, embodiment=embodiment, actions=actions, poses=poses,
        instructions=[InstructionText(f"{eid}-gen", "generated", style, instr.text, instr.mentions)],
        goal={"type": "point", "x": round(gx, 4), "y": round(gy, 4), "success_radius_m": SUCCESS_M,
              "landmarks": chosen, "waypoints": [[round(x, 4), round(y, 4)] for x, y in spots]},
        success=bool(success),
        metrics={"path_length": path, "geodesic_distance": geo, "reference_path_length": ref_len,
                 "distance_to_goal": goal_dist, "spl": (ref_len / max(path, ref_len)) if success else 0.0,
                 "steps": len(actions), "stopped": stopped},
        expert="route-follower", extra={"legs": legs},
    )



class VLNTask(Task):
    name = NAME
    success_m = SUCCESS_M
    makes_lowlevel = True
    has_relabeler = True
    mean_frames = 63.3

    def plan_episode(self, ctx, rng, meta, embodiment, max_steps, expert):
        return plan_episode(ctx, rng, meta, embodiment, max_steps)

    def relabeling(self, ctx: SceneContext, gt: EpisodePlan) -> Relabeling:
        """Toward the next landmark not yet reached; success within 3 m of the goal point."""
        gx, gy = gt.goal["x"], gt.goal["y"]
        navmap = ctx.navmap(gt.embodiment.radius)
        ref = float(gt.metrics.get("reference_path_length", gt.metrics.get("path_length", 0.0)))
        return Relabeling(Relabeler(navmap, [tuple(w) for w in gt.goal["waypoints"]], gt.poses),
                          lambda p: math.hypot(p[0] - gx, p[1] - gy), SUCCESS_M, ref)

    def recipe_keys(self) -> dict[str, type]:
        return {"vln_gt_samples": int, "vln_dagger_samples": int, "vln_lowlevel_samples": int,
                "vln_mean_frames": float}

    def slices(self, keys: dict) -> list[SliceSpec]:
        """Ground truth with its low-level windows (no frames of their own), then DAgger."""
        gt, low, dagger = (keys.get(f"vln_{k}_samples", 0) for k in ("gt", "lowlevel", "dagger"))
        mean = keys.get("vln_mean_frames", self.mean_frames)
        if gt and low > gt:
            raise ConfigError("vln_lowlevel_samples cannot exceed vln_gt_samples")
        share = low / gt if gt else 0.0
        out = []
        if gt:
            out.append(SliceSpec("gt", gt + low, gt, mean, mean * share, {"lowlevel_share": share}))
        if dagger:
            out.append(SliceSpec("dagger", dagger, dagger, mean, 0.0, {"lowlevel_share": 0.0}))
        return out


TASK = VLNTask()

"""Human following: "Follow the man in the blue t-shirt." among 2-6 walking humans.

Episode: humans by scene area (one per 15 m2, 2-6), distinct avatars (so descriptions
single the target out), each walking an OMPL path between random waypoints in the open at a
steady 0.08-0.12 m per agent step, never within 0.75 m of another human at the same step
(a human with no such walk is left out); the target's path is 6-18 m. The robot starts 1.5 m behind the
target, facing it. The expert is `experts.follower.HumanFollower`. Success: STOP within
2 m of the target, facing it (within 45 degrees), after the target's last waypoint.

Following rate (FR): the share of steps at which the target is 1-2.5 m away and in view
(`experts.follower.sees`: inside the horizontal field of view, clear line of sight). Collisions are counted apart:
robot-caused (the robot's move ends within reach of a human; the expert never does this)
and human-caused (a human walks into the robot's reach while the robot turns or waits).
"""

from __future__ import annotations

import math

import numpy as np

from datagen.episode import EpisodePlan, InstructionText, SceneContext
from datagen.errors import EpisodeSamplingError
from datagen.language import lexicon
from datagen.language.words import pick
from datagen.tasks.base import Task
from datagen.tasks.common import main_component, path_length
from datagen.world.actions import TURN_RAD, Action, Pose, step
from datagen.world import markup
from datagen.world.embodiment import Embodiment
from datagen.world.humans import AVATARS, HUMAN_RADIUS_M
from experts.follower import BAND_M as FR_BAND_M
from experts.follower import HORIZON, HumanFollower, sees
from experts.walks import plan_path, resample

NAME = "follow"
SUCCESS_M = 2.0
TARGET_PATH_M = (6.0, 18.0)
APART_M = 2 * HUMAN_RADIUS_M + 0.25
OPEN_M = (0.8, 0.6, 0.0)  # waypoints this far from walls, the first that fits: humans never stop in doorways
WALK_SPEED_M = (0.08, 0.12)  # per agent step: under the 0.15 m cap, so a robot that also turns keeps up


def instruction(rng, avatar) -> str:
    short = f"{avatar.sex} in {avatar.top_color}"
    return pick(rng, [f"Follow the {avatar.description}.", f"Stay behind the {short}.",
                      f"Keep following the {avatar.description}.", f"Walk after the {short}.",
                      f"Follow the {short} wherever they go."])


def _walk(navmap, reachable, rng, length_m, open_m: float, others=(), paces: int = 1) -> np.ndarray | None:
    """A path of about length_m through random waypoints in the open (clearance >= open_m,
    so a human never stops in a doorway), resampled to per-step poses at a random pace that
    keeps it apart from the walks of `others` (up to `paces` paces are tried: two people
    whose paths cross usually miss each other at another pace)."""
    ii, jj = np.nonzero(reachable & (navmap.clear_m >= open_m))
    if len(ii) == 0:
        return None
    k = int(rng.integers(len(ii)))
    pts = [navmap.frame.to_world(int(ii[k]), int(jj[k]))]
    total = 0.0
    for _ in range(16):
        if total >= length_m[0]:
            break
        k = int(rng.integers(len(ii)))
        nxt = navmap.frame.to_world(int(ii[k]), int(jj[k]))
        # onward, not back: each waypoint farther from where the walk began (people walking
        # somewhere rarely turn round, and a follower then keeps its place behind them)
        if math.dist(nxt, pts[-1]) < 2.0 or math.dist(nxt, pts[0]) < math.dist(pts[-1], pts[0]) + 1.5:
            continue
        leg = plan_path(navmap, pts[-1], nxt, int(rng.integers(2**31)))
        if leg is None:
            continue
        seg = sum(math.dist(a, b) for a, b in zip(leg, leg[1:]))
        if total + seg > length_m[1]:
            continue
        pts += leg[1:]
        total += seg
    if total < length_m[0]:
        return None
    for _ in range(paces):
        track = resample(pts, float(rng.uniform(*WALK_SPEED_M)))
        if navmap.free_points(track[:, 0], track[:, 1]).all() and all(_apart(track, o) for o in others):
            return track
    return None


def _apart(a: np.ndarray, b: np.ndarray) -> bool:
    """People do not walk through each other: two walks never come within APART_M at the
    same step (either standing at its end once done)."""
    n = max(len(a), len(b))
    pa = a[np.minimum(np.arange(n), len(a) - 1), :2]
    pb = b[np.minimum(np.arange(n), len(b) - 1), :2]
    return bool((np.hypot(*(pa - pb).T) >= APART_M).all())


def human_state(track: np.ndarray, t: int) -> tuple[float, float, float, float]:
    """(x, y, yaw, gait phase) of a human at agent step t: it stands still after its path."""
    k = min(t, len(track) - 1)
    moving = t < len(track) - 1
    return float(track[k, 0]), float(track[k, 1]), float(track[k, 2]), (k * 1.1 if moving else 0.0)


def plan_episode(ctx: SceneContext, rng: np.random.Generator, meta: dict, embodiment: Embodiment,
                 max_steps: int) -> EpisodePlan:
    spec = ctx.spec
    navmap = ctx.navmap(embodiment.radius)
    walk_map = ctx.navmap(max(HUMAN_RADIUS_M, embodiment.radius) + 0.05)  # humans go where the robot can follow
    reachable = main_component(navmap) & main_component(walk_map)
    area = sum(r.area for r in spec.rooms)
    n = int(np.clip(round(area / 15.0), 2, 6))
    chosen = [AVATARS[int(k)] for k in rng.choice(len(AVATARS), size=n, replace=False)]
    target = chosen[0]
    tracks = {}
    for open_m in OPEN_M:  # the target's walk first: in the open if the flat has room for it
        track = next((t for t in (_walk(walk_map, reachable, rng, TARGET_PATH_M, open_m) for _ in range(3))
                      if t is not None), None)
        if track is not None:
            tracks[target.key] = track
            break
    for a in chosen[1:]:
        for _ in range(6):
            track = _walk(walk_map, reachable, rng, (3.0, 12.0), open_m, list(tracks.values()), paces=3)
            if track is not None:
                tracks[a.key] = track
                break
    if target.key not in tracks:
        raise EpisodeSamplingError("no walking path for the target")
    chosen = [a for a in chosen if a.key in tracks]  # a human with no walk apart from the others stays out
    if len(chosen) < 2:
        raise EpisodeSamplingError("no second human walks apart from the target")
    t0 = tracks[target.key][0]
    start = None
    for back in (1.5, 1.2, 1.8, 1.0):
        for dyaw in (0.0, 0.4, -0.4, 0.8, -0.8):
            bx = t0[0] - math.cos(t0[2] + dyaw) * back
            by = t0[1] - math.sin(t0[2] + dyaw) * back
            if navmap.is_free(bx, by):
                face = math.atan2(t0[1] - by, t0[0] - bx)
                start = Pose(bx, by, math.remainder(round(face / TURN_RAD) * TURN_RAD, 2 * math.pi))
                break
        if start:
            break
    if start is None:
        raise EpisodeSamplingError("no free start behind the target")
    follower = HumanFollower(navmap, math.radians(embodiment.hfov_deg))
    actions, poses, pose = [], [], start
    order = [target] + [a for a in chosen if a is not target]
    states: dict[str, list] = {a.key: [] for a in chosen}
    fr_hits, robot_hits, human_hits = 0, 0, 0
    target_track = tracks[target.key]
    limit = min(max_steps, len(target_track) + 150)
    reach = navmap.radius + HUMAN_RADIUS_M
    for t in range(limit):
        for a in chosen:
            states[a.key].append(human_state(tracks[a.key], t))
        future = np.array([[human_state(tracks[a.key], t + k)[:2] for a in order] for k in range(HORIZON + 1)])
        tx, ty = future[0, 0]
        action = follower.act(pose, future, t >= len(target_track) - 1)
        dist = math.hypot(tx - pose.x, ty - pose.y)
        in_view = sees(navmap, pose.x, pose.y, pose.yaw, (tx, ty), math.radians(embodiment.hfov_deg))[0]
        fr_hits += FR_BAND_M[0] <= dist <= FR_BAND_M[1] and in_view
        actions.append(int(action))
        poses.append(pose)
        if action == Action.STOP:
            break
        new, _ = step(pose, action, navmap)
        others_next = future[1]
        near_next = np.hypot(others_next[:, 0] - new.x, others_next[:, 1] - new.y) < reach
        if near_next.any():
            if action == Action.FORWARD:
                robot_hits += 1
            else:
                human_hits += 1
        pose = new
    final = poses[-1]
    tx, ty = states[target.key][-1][:2]
    dist = math.hypot(tx - final.x, ty - final.y)
    rel = abs(math.remainder(math.atan2(ty - final.y, tx - final.x) - final.yaw, 2 * math.pi))
    stopped = actions[-1] == Action.STOP
    success = bool(stopped and dist <= SUCCESS_M and rel <= math.radians(45))
    eid = meta["episode_id"]
    return EpisodePlan(
        episode_id=eid, task=NAME, source=meta["source"], split=meta["split"], index=meta["index"],
        scene_seed=spec.seed, embodiment=embodiment, actions=actions, poses=poses,
        instructions=[InstructionText(f"{eid}-gen", "generated", "follow", instruction(rng, target))],
        goal={"type": "human", "target": target.key, "description": target.description,
              "humans": [a.key for a in chosen],
              # where every human is at each step (x, y, yaw; mm): the target's track is the task's ground truth
              "tracks": {k: [[round(v[0], 3), round(v[1], 3), round(v[2], 3)] for v in states[k]] for k in states}},
        success=success,
        metrics={"path_length": path_length(poses), "geodesic_distance": 0.0, "spl": 0.0, "distance_to_goal": dist,
                 "following_rate": fr_hits / len(actions), "robot_collisions": robot_hits,
                 "human_collisions": human_hits, "steps": len(actions), "stopped": stopped},
        expert="human-follower",
        extra={"humans": {k: [list(s) for s in v] for k, v in states.items()}},
    )



class FollowTask(Task):
    name = NAME
    success_m = SUCCESS_M
    needs_humans = True
    slot_families = ("person",)
    mean_frames = 91.8

    def plan_episode(self, ctx, rng, meta, embodiment, max_steps, expert):
        return plan_episode(ctx, rng, meta, embodiment, max_steps)

    def rephrase(self, rng, text, style):
        return lexicon.rephrase_follow(rng, text)

    def stats_extras(self, metrics: list[dict]) -> dict:
        return {"FR": float(np.mean([m.get("following_rate", 0.0) for m in metrics])) if metrics else 0.0,
                "robot_collisions": int(sum(m.get("robot_collisions", 0) for m in metrics)),
                "human_collisions": int(sum(m.get("human_collisions", 0) for m in metrics))}

    def moving_entities(self, goal: dict):
        tracks = goal.get("tracks")
        return (lambda t: markup.human_entities(tracks, t)) if tracks else None


TASK = FollowTask()

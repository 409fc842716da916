"""EQA: answer a question about an object after walking to where it can be seen.

Questions come from the scene, MP3D-EQA style, and are asked only where the answer is
unambiguous in that scene:
  color            "What color is the bed?"                 exactly one bed in the scene
  color_room       "What color is the couch in the living room?"  one couch in that room,
                                                             and that room type is unique
  location         "What room is the chair located in?"     every chair in one room type
The expert walks the shortest path to the object's viewpoint, turns to face it and STOPs;
every step is a nav sample with the question as instruction, and one answer sample after
STOP carries the whole video and the answer. Success: STOP with the object in view within
2 m. Object colours name what is drawn (see palette.py); plants are asked about by room only.
"""

from __future__ import annotations

import numpy as np

from datagen.episode import EpisodePlan, InstructionText, SceneContext
from datagen.errors import EpisodeSamplingError
from datagen.language import lexicon
from datagen.language.words import noun
from datagen.tasks.base import SliceSpec, Task
from datagen.tasks.common import main_component, path_length, random_start, spl, viewpoint
from datagen.rng import make_rng
from datagen.world.actions import FORWARD_M, Action, Pose, step
from datagen.world.embodiment import Embodiment
from experts import visibility
from experts.geodesic import GeodesicFollower, finish_facing

NAME = "eqa"
COLOR_CATEGORIES = ("chair", "couch", "tv", "toilet", "bed", "table", "cabinet", "fridge", "lamp", "shelf", "rug",
                    "picture", "sink")
LOCATION_CATEGORIES = COLOR_CATEGORIES + ("plant",)
QUESTION_TYPES = ("color", "color_room", "location")
SEE_M = 2.0
LENGTH_SPREAD = 0.5  # a slice asking for a mean length draws lengths within +-50% of it
START_CANDIDATES = 16
# an episode's frames from its start's geodesic distance, fitted over 200 episodes (r = 0.99):
# the lattice of 30-degree turns makes paths zigzag, and it turns to go and to face
FRAMES_PER_STEP, TURN_FRAMES = 1.38, 3.7


def questions(spec) -> dict[str, list[tuple[str, str, str]]]:
    """(question, answer, object id) by type, for every unambiguous question in the scene."""
    out: dict[str, list] = {t: [] for t in QUESTION_TYPES}
    room_types = [r.type for r in spec.rooms]
    for cat in sorted({o.category for o in spec.objects}):
        objs = spec.objects_of(cat)
        if cat in COLOR_CATEGORIES and len(objs) == 1:
            out["color"].append((f"What color is the {noun(cat)}?", objs[0].color, objs[0].id))
        if cat in COLOR_CATEGORIES and len(objs) > 1:
            for room in spec.rooms:
                here = [o for o in objs if o.room == room.id]
                if len(here) == 1 and room_types.count(room.type) == 1:
                    out["color_room"].append((f"What color is the {noun(cat)} in the {room.type}?", here[0].color,
                                              here[0].id))
        if cat in LOCATION_CATEGORIES and len({spec.room(o.room).type for o in objs}) == 1:
            out["location"].append((f"What room is the {noun(cat)} located in?", spec.room(objs[0].room).type,
                                    objs[0].id))
    return out


def choose_question(spec, rng: np.random.Generator) -> tuple[str, str, str, str]:
    """(type, question, answer, object id): a type, then an answer, then a question with it,
    so that a scene full of living-room objects does not make "living room" guessable."""
    qs = questions(spec)
    kinds = [t for t in QUESTION_TYPES if qs[t]]
    if not kinds:
        raise EpisodeSamplingError("no unambiguous question in this scene")
    kind = kinds[int(rng.integers(len(kinds)))]
    answers = sorted({a for _, a, _ in qs[kind]})
    answer = answers[int(rng.integers(len(answers)))]
    options = [q for q in qs[kind] if q[1] == answer]
    question, answer, oid = options[int(rng.integers(len(options)))]
    return kind, question, answer, oid


def wanted_frames(mean: float, seed: int, index: int) -> float:
    """The length episode `index` aims at when a slice asks for a mean: pairs of episodes
    (2j, 2j + 1) aim at mean * (1 +- w u), u drawn per pair, so each pair averages the mean."""
    u = float(make_rng(seed, "eqa-length", index // 2).uniform(-1.0, 1.0))
    return mean * (1.0 + LENGTH_SPREAD * (u if index % 2 == 0 else -u))


def _start(navmap, reachable, rng, field, wanted: float | None) -> Pose:
    """A random start; with a wanted length, the one of START_CANDIDATES random starts whose
    geodesic distance to the view best fits it."""
    if wanted is None:
        return random_start(navmap, reachable, rng)
    starts = [random_start(navmap, reachable, rng) for _ in range(START_CANDIDATES)]
    fit = [abs(FRAMES_PER_STEP * navmap.distance(field, s.x, s.y) / FORWARD_M + TURN_FRAMES - wanted) for s in starts]
    return starts[int(np.argmin(fit))]


def plan_episode(ctx: SceneContext, rng: np.random.Generator, meta: dict, embodiment: Embodiment,
                 max_steps: int) -> EpisodePlan:
    spec = ctx.spec
    navmap = ctx.navmap(embodiment.radius)
    reachable = main_component(navmap)
    kind, question, answer, oid = choose_question(spec, rng)
    obj = spec.object(oid)
    view = viewpoint(navmap, obj, reachable)
    if view is None:
        raise EpisodeSamplingError(f"{oid} cannot be approached")
    field = navmap.geodesic_field(navmap.point_goal(*view), ("point", round(view[0], 4), round(view[1], 4)))
    mean = meta.get("params", {}).get("mean_frames")
    start = _start(navmap, reachable, rng, field, None if mean is None else wanted_frames(mean, meta["seed"],
                                                                                          meta["index"]))
    follower = GeodesicFollower(navmap)
    actions, poses, pose = [], [], start
    while len(actions) < max_steps:
        a = follower.act(field, pose)
        if a == Action.STOP:
            finish_facing(navmap, pose, *obj.pos, actions, poses)
            break
        actions.append(int(a))
        poses.append(pose)
        pose, _ = step(pose, a, navmap)
    final = poses[-1]
    stopped = bool(actions) and actions[-1] == Action.STOP
    seen = visibility.object_visible(navmap, final, obj, embodiment.hfov_deg, SEE_M + 1.0)
    success = bool(stopped and seen and obj.distance_to(final.x, final.y) <= SEE_M)
    path = path_length(poses)
    shortest = navmap.distance(field, start.x, start.y)
    eid = meta["episode_id"]
    return EpisodePlan(
        episode_id=eid, task=NAME, source=meta["source"], split=meta["split"], index=meta["index"],
        scene_seed=spec.seed, embodiment=embodiment, actions=actions, poses=poses,
        instructions=[InstructionText(f"{eid}-gen", "generated", "eqa", question, (oid,))],
        goal={"type": "question", "question_type": kind, "object": oid, "answer": answer, "viewpoint": list(view)},
        success=success,
        metrics={"path_length": path, "geodesic_distance": shortest, "spl": spl(success, shortest, path),
                 "distance_to_goal": obj.distance_to(final.x, final.y), "steps": len(actions), "stopped": stopped},
        expert="shortest-path", answer=answer,
    )


class EQATask(Task):
    name = NAME
    success_m = SEE_M
    slot_families = ("question",)
    mean_frames = 29.7

    def plan_episode(self, ctx, rng, meta, embodiment, max_steps, expert):
        return plan_episode(ctx, rng, meta, embodiment, max_steps)

    def recipe_keys(self) -> dict[str, type]:
        return {"eqa_nav_samples": int, "eqa_answer_samples": int, "eqa_mean_frames": float}

    def slices(self, keys: dict) -> list[SliceSpec]:
        """Both targets at once: an answer sample per episode, so the episodes aim at the
        mean length nav / answers (the paper's 240k / 10k: 24 frames); one answer each."""
        nav, answers = keys.get("eqa_nav_samples", 0), keys.get("eqa_answer_samples", 0)
        if not nav:
            return []
        if not answers:
            return [SliceSpec("gt", nav, nav, keys.get("eqa_mean_frames", self.mean_frames))]
        mean = nav / answers
        return [SliceSpec("gt", nav + answers, nav, mean, 1.0, {"task_params": (("mean_frames", round(mean, 4)),)})]

    def rephrase(self, rng, text, style):
        return lexicon.rephrase_question(rng, text)


TASK = EQATask()

"""ObjectNav and EQA checked against what the renderer draws (segmentation), not only the SceneSpec."""

import collections
import colorsys

import numpy as np
import pytest

from datagen.config import RolloutConfig
from datagen.episode import SceneContext
from datagen.identity import scene_seed
from datagen.planning import plan_one
from datagen.world import scenegen
from datagen.world.palette import COLORS
from datagen.world.sim import Sim

ACHROMATIC = {"white", "gray", "black"}


def planned(task, n, per_scene=5, **kw):
    config = RolloutConfig(task=task, episodes_per_scene=per_scene, **kw)
    out, ctxs = [], {}
    for i in range(n):
        seed = scene_seed(config, i)
        if seed not in ctxs:
            ctxs = {seed: SceneContext.build(scenegen.generate(seed))}
        plan, why = plan_one(config, ctxs[seed], i)
        if plan is not None:
            out.append((ctxs[seed].spec, plan))
    return out


def seen_objects(sim, plan, t):
    seg = sim.segment(plan.poses[t], plan.embodiment.camera_height)
    objs = sim.object_of_geom()
    return seg, {objs[g] for g in np.unique(seg) if g >= 0 and objs[g]}


@pytest.fixture(scope="module")
def objectnav_plans():
    return planned("objectnav", 8)


def test_objectnav_starts_blind_and_ends_in_front_of_the_target(objectnav_plans):
    assert len(objectnav_plans) >= 6
    for spec, plan in objectnav_plans:
        instances = set(plan.goal["instances"])
        with Sim(spec, 64, 64, plan.embodiment.hfov_deg) as sim:
            _, first = seen_objects(sim, plan, 0)
            _, last = seen_objects(sim, plan, len(plan.poses) - 1)
        assert not (first & instances), (plan.episode_id, first & instances)
        visible = last & instances
        assert visible, plan.episode_id
        final = plan.poses[-1]
        assert min(spec.object(o).distance_to(final.x, final.y) for o in visible) <= 1.0
        assert plan.actions[-1] == 0 and plan.success


def test_objectnav_explores_rather_than_walking_straight(objectnav_plans):
    ratios = [p.metrics["path_ratio"] for _, p in objectnav_plans]
    assert np.mean(ratios) > 1.1


def _rgb_name_ok(mean_rgb, name):
    h, s, v = colorsys.rgb_to_hsv(*(np.asarray(mean_rgb) / 255.0))
    if name in ACHROMATIC:
        return s < 0.3
    # among chromatic palette colours, the drawn hue is nearest the named one
    def hue(c):
        return colorsys.rgb_to_hsv(*COLORS[c])[0]
    dist = {c: min(abs(hue(c) - h), 1 - abs(hue(c) - h)) for c in COLORS if c not in ACHROMATIC}
    return s >= 0.2 and min(dist, key=dist.get) in (name, *[c for c in dist if abs(dist[c] - dist[name]) < 0.03])


def test_eqa_answers_are_true_of_scene_and_last_frame():
    plans = planned("eqa", 50, per_scene=1)  # 50 scenes: answers vary with the scene
    assert len(plans) >= 45
    by_type = collections.defaultdict(collections.Counter)
    for spec, plan in plans:
        goal = plan.goal
        obj = spec.object(goal["object"])
        kind, answer = goal["question_type"], plan.answer
        by_type[kind][answer] += 1
        if kind == "location":
            assert answer == spec.room(obj.room).type
            assert all(spec.room(o.room).type == answer for o in spec.objects_of(obj.category))
        else:
            assert answer == obj.color
            same = [o for o in spec.objects_of(obj.category)
                    if kind == "color" or spec.room(o.room).type == spec.room(obj.room).type]
            assert same == [obj]
        with Sim(spec, 96, 96, plan.embodiment.hfov_deg) as sim:
            t = len(plan.poses) - 1
            seg, seen = seen_objects(sim, plan, t)
            assert obj.id in seen, (plan.episode_id, plan.instruction.text)
            if kind != "location":
                rgb = sim.render(plan.poses[t], plan.embodiment.camera_height)
                names = [sim.model.geom(g).name for g in range(sim.model.ngeom)]
                colored = [g for g, n in enumerate(names) if n.startswith(f"obj/{obj.id}/")
                           and obj.parts[int(n.rsplit("/", 1)[1])].color == answer]
                mask = np.isin(seg, colored)
                assert mask.sum() > 0, plan.episode_id
                assert _rgb_name_ok(rgb[mask].mean(axis=0), answer), (answer, rgb[mask].mean(axis=0))
    assert set(by_type) == {"color", "color_room", "location"}


def test_eqa_answers_are_not_guessable():
    """Over 300 scenes, no answer is more than 40% of its question type."""
    from datagen.rng import make_rng
    from datagen.tasks.eqa import choose_question

    by_type = collections.defaultdict(collections.Counter)
    for i in range(300):
        spec = scenegen.generate(scenegen.split_seed("train", 10_000 + i))
        kind, _, answer, _ = choose_question(spec, make_rng("eqa-dist", i))
        by_type[kind][answer] += 1
    for kind, counts in by_type.items():
        assert max(counts.values()) <= 0.4 * sum(counts.values()), (kind, counts.most_common(3))


def test_eqa_episodes_aim_at_the_mean_length_both_targets_need():
    """240k navigation and 10k answer samples need 24-frame episodes: asked for a mean, EQA
    plans episodes that average it (pairs aim at mean +- a spread), where the expert alone
    averages about 30."""
    from datagen.planning import planned
    from datagen.tasks.eqa import wanted_frames

    assert all(wanted_frames(24.0, 0, 2 * j) + wanted_frames(24.0, 0, 2 * j + 1) == pytest.approx(48.0)
               for j in range(20))
    config = RolloutConfig(task="eqa", width=64, height=64, episodes_per_scene=4, task_params=(("mean_frames", 24.0),))
    lengths = [len(p.poses) for _, p, _ in planned(config, range(120), inline=True) if p is not None]
    assert len(lengths) >= 100 and abs(np.mean(lengths) / 24.0 - 1) < 0.06
    free = [len(p.poses) for _, p, _ in planned(config.replace(task_params=()), range(60), inline=True) if p]
    assert np.mean(free) > 27

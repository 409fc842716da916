"""The VLN expert's quality and the route instructions' truth, checked on planned episodes
(no rendering needed: experts and language work on the navmap)."""

import numpy as np
import pytest

from datagen.config import RolloutConfig
from datagen.episode import SceneContext
from datagen.language.referring import landmarks, refer
from datagen.identity import scene_seed
from datagen.planning import plan_one
from datagen.world import scenegen
from datagen.world.actions import step

CONFIG = RolloutConfig(episodes_per_scene=4)


@pytest.fixture(scope="module")
def plans():
    out, ctxs = [], {}
    for i in range(12):
        seed = scene_seed(CONFIG, i)
        if seed not in ctxs:
            ctxs[seed] = SceneContext.build(scenegen.generate(seed))
        plan, why = plan_one(CONFIG, ctxs[seed], i)
        assert plan is not None, why
        out.append((ctxs[seed], plan))
    return out


def test_expert_succeeds_and_stops_close(plans):
    final = [p.metrics["distance_to_goal"] for _, p in plans]
    assert all(p.success for _, p in plans)
    assert np.mean(final) < 0.5
    assert np.mean([p.metrics["spl"] for _, p in plans]) >= 0.9


def test_routes_are_as_long_as_their_style_says(plans):
    """Landmarks are picked on approximate distances; the route kept must still measure
    within its style's range on the episode's own map."""
    from datagen.tasks.vln import STYLES

    for _, plan in plans:
        lo, hi = STYLES[plan.instruction.style][1]
        assert lo <= plan.metrics["reference_path_length"] <= hi


def test_poses_follow_the_action_model(plans):
    for ctx, plan in plans:
        nm = ctx.navmap(plan.embodiment.radius)
        for t in range(len(plan.actions) - 1):
            assert step(plan.poses[t], plan.actions[t], nm)[0] == plan.poses[t + 1]


def test_named_objects_exist_and_lie_beside_the_route(plans):
    styles = set()
    for ctx, plan in plans:
        ins = plan.instruction
        styles.add(ins.style)
        assert ins.text and ins.mentions
        for oid in ins.mentions:
            obj = ctx.spec.object(oid)  # raises if the object does not exist
            gap = min(obj.distance_to(p.x, p.y) for p in plan.poses)
            assert gap <= 2.5, (oid, gap, ins.text)
    assert styles == {"r2r", "rxr"}


def _matches(spec, obj, ref_attrs):
    """Independent reading of a reference: which objects fit its category/colour/room?"""
    out = []
    for o in spec.objects:
        if o.category != obj.category:
            continue
        if "color" in ref_attrs and o.color != obj.color:
            continue
        if "room" in ref_attrs and spec.room(o.room).type != spec.room(obj.room).type:
            continue
        out.append(o.id)
    return out


@pytest.mark.parametrize("seed", [0, 3, 7])
def test_references_single_out_their_object(seed):
    spec = scenegen.generate(seed)
    refs = landmarks(spec)
    assert len(refs) >= 8
    for oid, ref in refs.items():
        obj = spec.object(oid)
        assert obj.color in ref.text or "color" not in ref.attributes
        if "relation" not in ref.attributes:
            assert _matches(spec, obj, ref.attributes) == [oid], ref.text
    unique_beds = spec.objects_of("bed")
    if len(unique_beds) == 1:
        assert refer(spec, unique_beds[0]).text == "the bed"

"""Human following: avatars look like their descriptions, walk where they can, and a
following episode rolls out into a valid dataset."""

import colorsys
import math

import numpy as np
import pytest

from datagen.config import RolloutConfig
from datagen.episode import SceneContext
from datagen.identity import scene_seed
from datagen.planning import plan_one
from datagen.store import well_known as wk
from datagen.tasks.follow import APART_M
from datagen.world import scenegen
from datagen.world.humans import AVATARS, HUMAN_RADIUS_M, avatar_parts
from datagen.world.palette import COLORS
from datagen.world.sim import Sim
from tests.conftest import rollout

ACHROMATIC = {"white", "gray", "black"}


def _hue_matches(rgb, name) -> bool:
    h, s, v = colorsys.rgb_to_hsv(*(np.asarray(rgb, float) / 255.0))
    if name in ACHROMATIC:
        return s < 0.3
    target = colorsys.rgb_to_hsv(*COLORS[name])[0]
    return s >= 0.2 and min(abs(h - target), 1 - abs(h - target)) < 0.06


def test_descriptions_are_distinct_and_true_of_the_render():
    assert len({a.description for a in AVATARS}) == len(AVATARS)
    spec = scenegen.generate(3)
    room = max(spec.rooms, key=lambda r: r.area)
    (x0, y0), _, (x1, y1), _ = room.polygon
    cx, cy = x0 + 0.7, (y0 + y1) / 2
    with Sim(spec, 160, 160, humans=True) as sim:
        names = [sim.model.geom(g).name for g in range(sim.model.ngeom)]
        pose = (cx, cy, 0.0)
        for a in AVATARS:
            views = []
            for yaw in (math.pi, 0.0):  # facing the camera, then its back (a bag hangs behind)
                sim.set_humans({a.key: (cx + 2.2, cy, yaw, 0.0)})
                views.append((sim.render(pose, 1.0), sim.segment(pose, 1.0)))
            rgb = np.concatenate([v[0] for v in views])
            seg = np.concatenate([v[1] for v in views])
            parts = avatar_parts(a)
            for part, color in a.colors().items():
                # the geoms drawn in the colour the description names for this part
                geoms = [g for g, n in enumerate(names) if n.startswith(f"human/{a.key}/")
                         and parts[n.split("/")[2]][int(n.split("/")[3])].color == color]
                pixels = rgb[np.isin(seg, geoms)]
                assert len(pixels) > 20, (a.key, part)
                share = np.mean([_hue_matches(p, color) for p in pixels])
                assert share > 0.15, (a.description, part, color, share)


@pytest.fixture(scope="module")
def follow_plans():
    config = RolloutConfig(task="follow", episodes_per_scene=3)
    out, ctxs = [], {}
    for i in range(6):
        seed = scene_seed(config, i)
        if seed not in ctxs:
            ctxs = {seed: SceneContext.build(scenegen.generate(seed))}
        plan, _ = plan_one(config, ctxs[seed], i, keep_failures=True)
        if plan is not None:
            out.append((ctxs[seed], plan))
    return out


def test_humans_are_distinct_and_walk_only_where_free(follow_plans):
    assert len(follow_plans) >= 4
    for ctx, plan in follow_plans:
        keys = plan.goal["humans"]
        descriptions = [next(a for a in AVATARS if a.key == k).description for k in keys]
        assert len(set(descriptions)) == len(descriptions) and 2 <= len(keys) <= 6
        walk = ctx.navmap(max(HUMAN_RADIUS_M, plan.embodiment.radius) + 0.05)
        for key, states in plan.extra["humans"].items():
            for (x, y, _, _), (x2, y2, _, _) in zip(states, states[1:]):
                assert walk.is_free(x, y), (plan.episode_id, key)
                assert math.hypot(x2 - x, y2 - y) <= 0.15 + 1e-9
        assert plan.metrics["robot_collisions"] == 0
        walks = [np.array(v)[:, :2] for v in plan.extra["humans"].values()]  # nobody walks through anybody
        for i, a in enumerate(walks):
            for b in walks[i + 1:]:
                assert np.hypot(*(a - b).T).min() >= APART_M


def test_follow_rollout_validates_and_logs_the_humans(tmp_path):
    import json

    import pyarrow.parquet as pq
    from mcap.reader import make_reader

    from datagen import cli

    out = tmp_path / "f"
    assert rollout(out, "--task", "follow", "--shards", "1", "--episodes-per-shard", "2", "--workers", "1",
                   "--mcap") == 0
    assert cli.main(["validate", str(out)]) == 0
    shard = next(d for d in (out / "shards").iterdir() if not d.name.startswith("."))
    ep = pq.read_table(shard / "episodes.parquet").to_pylist()[0]
    goal = json.loads(ep["goal"])
    assert set(goal["tracks"]) == set(goal["humans"]) and all(len(t) == ep["num_frames"] for t in goal["tracks"].values())
    with open(shard / "episodes.mcap", "rb") as f:
        first = next(json.loads(m.data) for _, _, m in make_reader(f).iter_messages(topics=[wk.TOPIC_MOVING]))
    assert {e["id"] for e in first["entities"]} == {f"human/{k}" for k in goal["humans"]}
    x, y, _ = goal["tracks"][goal["target"]][0]
    target = next(e for e in first["entities"] if e["id"] == f"human/{goal['target']}")
    assert target["cylinders"][0]["pose"]["position"]["x"] == x

import math

import mujoco
import numpy as np
import pytest

from datagen.errors import ConfigError
from datagen.world import mjcf, scenegen
from datagen.world.navmap import NavMap
from datagen.world.spec import OBJECTNAV_CATEGORIES, ROOM_TYPES

SEEDS = [0, 1, 2, 5, 11]


def rooms_connected(spec, navmap: NavMap) -> bool:
    """Every room has free cells and all of them lie in one connected component."""
    from datagen.world.navmap import components

    labels = components(navmap.free)
    per_room = []
    for k in range(len(spec.rooms)):
        cells = labels[(navmap.rooms == k) & navmap.free]
        if cells.size == 0:
            return False
        per_room.append(np.bincount(cells).argmax())
    return len(set(per_room)) == 1


@pytest.mark.parametrize("seed", SEEDS)
def test_scene_compiles_connected_and_has_categories(seed):
    spec = scenegen.generate(seed)
    assert 3 <= len(spec.rooms) <= 8
    assert {r.type for r in spec.rooms} <= set(ROOM_TYPES)
    model = mujoco.MjModel.from_xml_string(mjcf.build(spec))
    assert model.nlight <= 8
    assert rooms_connected(spec, NavMap.build(spec, 0.3))
    assert len({o.category for o in spec.objects} & set(OBJECTNAV_CATEGORIES)) >= 4
    for room in spec.rooms:
        (x0, y0), _, (x1, y1), _ = room.polygon
        assert 2.5 - 1e-9 <= x1 - x0 <= 6.0 + 1e-9 and 2.5 - 1e-9 <= y1 - y0 <= 6.0 + 1e-9
    for door in spec.doors:
        assert 0.8 <= door.width <= 1.0


def test_generation_is_byte_identical(scene7):
    again = scenegen.generate(7)
    assert again.to_json() == scene7.to_json()
    assert mjcf.build(again) == mjcf.build(scene7)
    assert scenegen.generate(8).to_json() != scene7.to_json()


def test_real_proportions(scene7):
    beds = scene7.objects_of("bed")
    for bed in beds:
        assert 1.95 <= 2 * bed.half_extents[1] <= 2.15 and 1.4 <= 2 * bed.half_extents[0] <= 1.8
    for chair in scene7.objects_of("chair"):
        seat = max(p.pos[2] for p in chair.parts if p.size[2] < 0.05)
        assert abs(seat - 0.43) < 0.03
    assert 2.5 <= scene7.ceiling_height <= 2.8


def test_wider_doors_for_larger_robots():
    spec = scenegen.generate(3, max_radius=0.45)
    assert all(d.width >= 2 * 0.45 + 0.25 - 1e-9 for d in spec.doors)
    assert rooms_connected(spec, NavMap.build(spec, 0.45))


def test_splits_are_disjoint():
    ranges = sorted(scenegen.SPLITS.values())
    assert all(a[1] <= b[0] for a, b in zip(ranges, ranges[1:]))
    assert scenegen.split_seed("val", 0) != scenegen.split_seed("train", 0)
    with pytest.raises(ConfigError, match="unknown split"):
        scenegen.split_seed("dev", 0)


@pytest.mark.parametrize("bad", [-1, 1.5, "7", True])
def test_bad_seed_is_a_clear_error(bad):
    with pytest.raises(ConfigError, match="seed"):
        scenegen.generate(bad)


def test_object_distance_is_to_footprint(scene7):
    obj = scene7.objects_of("bed")[0]
    assert obj.distance_to(*obj.pos) == 0.0
    x = obj.pos[0] + abs(math.cos(obj.yaw)) * obj.half_extents[0] + abs(math.sin(obj.yaw)) * obj.half_extents[1] + 0.5
    assert obj.distance_to(x, obj.pos[1]) == pytest.approx(0.5, abs=1e-4)

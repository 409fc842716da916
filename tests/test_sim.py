import math
from pathlib import Path

import numpy as np
import pytest

from datagen import cli
from datagen.errors import SceneError
from datagen.rng import make_rng
from datagen.world import annotation
from datagen.world.actions import Pose
from datagen.world.navmap import NavMap
from datagen.world.embodiment import Embodiment
from datagen.world.sim import Sim

DATA = Path(__file__).parent / "data"


def random_poses(navmap, n, key):
    rng = make_rng(*key)
    ii, jj = np.nonzero(navmap.free)
    picks = rng.integers(len(ii), size=n)
    return [Pose(*navmap.frame.to_world(ii[k], jj[k]), float(rng.uniform(-math.pi, math.pi))) for k in picks]


@pytest.fixture(scope="module")
def sims(scene7):
    culled, plain = Sim(scene7, 96, 96, cull=True), Sim(scene7, 96, 96, cull=False)
    yield culled, plain
    culled.close()
    plain.close()


def test_render_shape_and_content(sims, navmaps7):
    culled, _ = sims
    img = culled.render(random_poses(navmaps7[0.2], 1, ("t", 0))[0], 1.0)
    assert img.shape == (96, 96, 3) and img.dtype == np.uint8
    assert img.std() > 5  # a room, not a blank frame


def test_culled_render_equals_unculled(sims, navmaps7):
    culled, plain = sims
    hidden = 0
    for pose in random_poses(navmaps7[0.2], 25, ("cull", 1)):
        a, b = culled.render(pose, 1.1), plain.render(pose, 1.1)
        assert np.array_equal(a, b)
        hidden += int((~culled.visible(pose)).sum())
    assert hidden > 25 * 0.5 * culled.model.ngeom  # culling really hides geoms


def test_culling_is_exact_in_doorways(sims, navmaps7):
    """Standing in or beside a doorway, looking every way: where portal culling is hardest."""
    culled, plain = sims
    nm = navmaps7[0.1]
    for door in nm.spec.doors:
        for off in (-0.4, 0.0, 0.4):
            x = door.center[0] + (off if door.axis == "y" else 0.0)
            y = door.center[1] + (off if door.axis == "x" else 0.0)
            if not nm.is_free(x, y):
                continue
            for k in range(0, 12, 2):
                pose = Pose(x, y, k * math.pi / 6)
                assert np.array_equal(culled.render(pose, 1.2), plain.render(pose, 1.2)), (door.id, off, k)


def test_render_is_deterministic(sims, navmaps7):
    culled, _ = sims
    pose = random_poses(navmaps7[0.2], 1, ("det", 2))[0]
    assert np.array_equal(culled.render(pose, 0.9), culled.render(pose, 0.9))


def test_embodiment_ranges():
    rng = make_rng("emb", 0)
    for _ in range(50):
        e = Embodiment.sample(rng)
        assert 0.88 <= e.camera_height <= 1.25 and 0.1 <= e.radius <= 0.3 and e.hfov_deg == 90
    assert Embodiment.sample(rng, camera_height=1.0, radius=0.2).radius == 0.2
    wide = Embodiment(1.0, 0.2, 90.0, 640, 480)
    assert wide.vfov_deg < 90 and wide.intrinsics()[0] == pytest.approx(320.0)


def test_user_scene_loads_navigates_and_renders():
    spec = annotation.load(DATA / "studio.xml", DATA / "studio.json")
    assert {o.category for o in spec.objects} == {"chair", "bed", "plant"}
    bed = spec.object("bed_0")
    assert bed.half_extents == pytest.approx((0.8, 1.0))
    nm = NavMap.build(spec, 0.2)
    assert not nm.is_free(*bed.pos) and nm.is_free(2.5, 1.0)
    with Sim(spec, 64, 64) as sim:
        assert sim.render(Pose(2.5, 1.0, math.pi), 1.0).std() > 5


def test_bad_annotations_are_clear_errors(tmp_path):
    bad_room = tmp_path / "a.json"
    bad_room.write_text('{"rooms": [{"id": "x", "type": "garage", "polygon": [[0,0],[1,0],[1,1]]}]}')
    with pytest.raises(SceneError, match="unknown room type 'garage'"):
        annotation.load(DATA / "studio.xml", bad_room)
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody><geom type='box'")
    with pytest.raises(SceneError, match="does not parse"):
        annotation.load(broken, DATA / "studio.json")


def test_cli_scenes_writes_map_and_views(tmp_path, capsys):
    out = tmp_path / "s7"
    assert cli.main(["scenes", "--seed", "7", "--out", str(out), "--views", "2", "--width", "64", "--height", "48"]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["map.png", "scene.json", "scene.xml", "view_0.png", "view_1.png"]


@pytest.mark.parametrize("argv, needle", [
    (["scenes", "--seed", "-3", "--out", "x"], "--seed"),
    (["scenes", "--scene", "nope.xml", "--out", "x"], "--annotation"),
    (["scenes", "--width", "5000", "--out", "x"], "resolution"),
    (["scenes", "--scene", str(DATA / "studio.json"), "--annotation", str(DATA / "studio.json"), "--out", "x"],
     "does not parse"),
])
def test_cli_bad_input_one_line_exit_2(argv, needle, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_same_pixels_as_mujoco_renderer(sims, navmaps7):
    """Sim draws through one shared GL context; the pixels equal mujoco.Renderer's."""
    import mujoco

    _, plain = sims
    bare = mujoco.Renderer(plain.model, 96, 96)
    try:
        for pose in random_poses(navmaps7[0.2], 5, ("bare", 3)):
            ours = plain.render(pose, 1.0)
            bare.update_scene(plain.data, camera=plain.camera_id)
            assert np.array_equal(ours, bare.render())
    finally:
        bare.close()

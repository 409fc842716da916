"""The action model driven into walls and through doorways at every radius."""

import math

import numpy as np
import pytest

from datagen.rng import make_rng
from datagen.world.actions import FORWARD_M, TURN_RAD, Action, Pose, forward_many, step, wrap
from datagen.world.navmap import components


def solid_clearance(navmap, x, y):
    """Distance (m) from a point to the nearest raw occupied cell centre."""
    i, j = navmap.frame.to_cell(x, y)
    return navmap.clear_m[i, j]


@pytest.mark.parametrize("radius", [0.1, 0.2, 0.3])
def test_random_walk_never_passes_a_wall(navmaps7, radius):
    nm = navmaps7[radius]
    rng = make_rng("test-walk", radius)
    ii, jj = np.nonzero(nm.free)
    collisions = 0
    for walk in range(6):
        k = int(rng.integers(len(ii)))
        pose = Pose(*nm.frame.to_world(ii[k], jj[k]), float(rng.uniform(-math.pi, math.pi)))
        for _ in range(150):
            action = int(rng.choice([1, 1, 1, 2, 3]))
            new, hit = step(pose, action, nm)
            collisions += hit
            if action == Action.FORWARD:
                moved = math.hypot(new.x - pose.x, new.y - pose.y)
                assert moved <= FORWARD_M + 1e-12
                assert new.yaw == pose.yaw
                # every point of the segment is free, and keeps radius - one cell from solids
                for t in np.linspace(0, 1, 26):
                    x, y = pose.x + t * (new.x - pose.x), pose.y + t * (new.y - pose.y)
                    assert nm.is_free(x, y)
                    assert solid_clearance(nm, x, y) >= radius - nm.frame.cell
            else:
                turn = wrap(new.yaw - pose.yaw)
                assert abs(abs(turn) - TURN_RAD) < 1e-12
                assert (new.x, new.y) == (pose.x, pose.y)
                assert (turn > 0) == (action == Action.TURN_LEFT)
            pose = new
    assert collisions > 0  # the walks really did hit walls


@pytest.mark.parametrize("radius", [0.1, 0.2, 0.3])
def test_walking_into_a_wall_stops_at_it(navmaps7, radius):
    nm = navmaps7[radius]
    room = nm.spec.rooms[0]
    x, y = room.center
    i, j = nm.frame.to_cell(x, y)
    # find a free start in the room, then walk west until blocked
    free_cells = np.argwhere(nm.free & (nm.rooms == 0))
    i, j = free_cells[np.argmin(np.abs(free_cells - [i, j]).sum(1))]
    pose = Pose(*nm.frame.to_world(i, j), math.pi)
    hits = 0
    for _ in range(40):
        pose, hit = step(pose, Action.FORWARD, nm)
        hits += hit
    assert hits > 30  # blocked and staying blocked
    x_wall = min(p[0] for p in room.polygon)
    assert pose.x - x_wall >= radius  # not through, not into the wall


@pytest.mark.parametrize("radius", [0.1, 0.2, 0.3])
def test_every_doorway_is_passable(navmaps7, radius):
    nm = navmaps7[radius]
    for door in nm.spec.doors:
        heading = math.pi / 2 if door.axis == "x" else 0.0
        cx, cy = door.center
        # start 1 m before the door, on the free cell closest to the door's axis line
        back = Pose(cx - math.cos(heading) * 1.0, cy - math.sin(heading) * 1.0, heading)
        assert nm.is_free(back.x, back.y), f"{door.id} approach blocked at r={radius}"
        pose = back
        for _ in range(8):
            pose, hit = step(pose, Action.FORWARD, nm)
            assert not hit, f"{door.id} blocked at r={radius}"
        assert nm.room_at(pose.x, pose.y) != nm.room_at(back.x, back.y)


def test_step_is_pure_and_float64(navmaps7):
    nm = navmaps7[0.2]
    ii, jj = np.nonzero(nm.free)
    pose = Pose(*nm.frame.to_world(ii[100], jj[100]), 0.3)
    a = step(pose, Action.FORWARD, nm)
    b = step(pose, Action.FORWARD, nm)
    assert a == b and all(type(v) is float for v in a[0])
    assert step(pose, Action.STOP, nm) == (pose, False)
    with pytest.raises(ValueError):
        step(pose, 7, nm)


def test_reachable_component(navmaps7):
    nm = navmaps7[0.3]
    labels = components(nm.free)
    assert labels.max() >= 1


def test_scalar_and_vector_geodesic_lookups_agree(navmaps7):
    nm = navmaps7[0.2]
    ii, jj = np.nonzero(nm.free)
    x, y = nm.frame.to_world(ii[0], jj[0])
    field = nm.geodesic_field(nm.point_goal(x, y), ("test", x, y))
    rng = make_rng("agree", 0)
    xs = rng.uniform(nm.frame.x0, nm.frame.x0 + nm.frame.shape[1] * nm.frame.cell, 500)
    ys = rng.uniform(nm.frame.y0, nm.frame.y0 + nm.frame.shape[0] * nm.frame.cell, 500)
    vec = nm.distances(field, xs, ys)
    for k in range(500):
        a, b = nm.distance(field, xs[k], ys[k]), vec[k]
        assert a == b or (math.isinf(a) and math.isinf(b))


@pytest.mark.parametrize("radius", [0.1, 0.2, 0.3])
def test_forward_in_the_open_equals_checking_every_substep(navmaps7, radius):
    """FORWARD skips its sub-step checks where the free space's distance transform says the
    whole move is clear: the result must be the same, bit for bit."""
    nm = navmaps7[radius]
    rng = make_rng("open-forward", radius)
    ii, jj = np.nonzero(nm.free)
    shortcut = 0
    for k in rng.integers(len(ii), size=400):
        x = nm.frame.x0 + (jj[k] + rng.random()) * nm.frame.cell
        y = nm.frame.y0 + (ii[k] + rng.random()) * nm.frame.cell
        yaws = rng.uniform(-math.pi, math.pi, 12)
        fast = forward_many(x, y, yaws, nm)  # one position: may take the shortcut
        full = forward_many(np.full(12, x), np.full(12, y), yaws, nm)  # one each: checks every sub-step
        for a, b in zip(fast, full):
            assert np.array_equal(a, b)
        shortcut += nm.clear_around(x, y, FORWARD_M)
    assert 20 < shortcut < 400  # both paths really ran


def test_coarse_map_distances_track_the_real_ones(navmaps7):
    """Routes are picked on a 2x coarser map: it must keep every reachable place reachable
    and its distances close to the real geodesics."""
    nm = navmaps7[0.1]
    coarse = nm.coarse()
    assert coarse.frame.cell == 2 * nm.frame.cell
    reach = components(nm.free)
    main = reach == np.bincount(reach[reach > 0]).argmax()
    ii, jj = np.nonzero(main)
    rng = make_rng("coarse", 0)
    for g in rng.integers(len(ii), size=4):
        gx, gy = nm.frame.to_world(ii[g], jj[g])
        fine = nm.geodesic_field(nm.point_goal(gx, gy), ("fine", gx, gy))
        rough = coarse.geodesic_field(coarse.point_goal(gx, gy), ("coarse", gx, gy))
        pick = rng.integers(len(ii), size=300)
        xs = nm.frame.x0 + (jj[pick] + 0.5) * nm.frame.cell
        ys = nm.frame.y0 + (ii[pick] + 0.5) * nm.frame.cell
        a, b = nm.distances(fine, xs, ys), coarse.distances(rough, xs, ys)
        assert np.isfinite(a).all() and np.isfinite(b).all()
        assert np.max(np.abs(a - b)) <= 0.2  # measured: at most 0.14 m on these scenes

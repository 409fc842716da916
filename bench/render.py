"""Frames/s of Sim.render() with and without culling, against a bare mujoco.Renderer.

Run for datagen's tessellation (one quad per box face) and MuJoCo's default (four), since
on llvmpipe per-geom vertex work is what culling saves and what the tessellation sets.

All three draw the same 6-room scene from the same poses in one run, so the printed
ratios hold on a noisy machine. Usage: python bench/render.py [--frames 200] [--seed S]
"""

from __future__ import annotations

import argparse
import math
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("LP_NUM_THREADS", "0")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from datagen.rng import make_rng  # noqa: E402
from datagen.world import mjcf, scenegen  # noqa: E402
from datagen.world.actions import Pose  # noqa: E402
from datagen.world.navmap import NavMap  # noqa: E402
from datagen.world.sim import Sim  # noqa: E402

SIZES = [(128, 128), (224, 224), (640, 480)]


def six_room_scene(start: int):
    seed = start
    while len(scenegen.generate(seed).rooms) != 6:
        seed += 1
    return scenegen.generate(seed)


def poses_for(spec, n: int) -> list[Pose]:
    nm = NavMap.build(spec, 0.2)
    rng = make_rng("bench-render", spec.seed)
    ii, jj = np.nonzero(nm.free)
    return [Pose(*nm.frame.to_world(ii[k], jj[k]), float(rng.uniform(-math.pi, math.pi)))
            for k in rng.integers(len(ii), size=n)]


def fps(render, poses, repeats: int = 3) -> float:
    """Best of `repeats` passes (the least disturbed by other load)."""
    for p in poses[:5]:
        render(p)
    best = 0.0
    for _ in range(repeats):
        t = time.perf_counter()
        for p in poses:
            render(p)
        best = max(best, len(poses) / (time.perf_counter() - t))
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--seed", type=int, default=3)

    args = ap.parse_args()
    spec = six_room_scene(args.seed)
    poses = poses_for(spec, args.frames)
    print(f"scene seed {spec.seed}: {len(spec.rooms)} rooms, LP_NUM_THREADS={os.environ['LP_NUM_THREADS']}")
    print(f"{'tessellation':>30} {'size':>9} {'geoms':>6} {'drawn':>6} {'bare fps':>9} {'no-cull':>8} {'culled':>8} "
          f"{'cull/no-cull':>12} {'culled/bare':>11}")
    xml = mjcf.build(spec)
    variants = {"datagen (1 quad/face)": xml, "MuJoCo default (4 quads/face)": xml.replace('numquads="1"', 'numquads="4"')}
    for (label, xml), (w, h) in [(v, s) for v in variants.items() for s in SIZES]:
        culled, plain = Sim(spec, w, h, cull=True, xml=xml), Sim(spec, w, h, cull=False, xml=xml)
        bare = mujoco.Renderer(plain.model, h, w)
        data = mujoco.MjData(plain.model)

        def bare_render(p, data=data, bare=bare, cam=plain.camera_id, mocap=plain.mocap_id):
            data.mocap_pos[mocap] = (p[0], p[1], 1.1)
            data.mocap_quat[mocap] = (math.cos(p[2] / 2), 0, 0, math.sin(p[2] / 2))
            mujoco.mj_kinematics(plain.model, data)
            mujoco.mj_camlight(plain.model, data)
            bare.update_scene(data, camera=cam)
            return bare.render()

        f_bare = fps(bare_render, poses)
        f_plain = fps(lambda p: plain.render(p, 1.1), poses)
        f_cull = fps(lambda p: culled.render(p, 1.1), poses)
        drawn = np.mean([culled.visible(p, 1.1).sum() for p in poses])
        print(f"{label:>30} {w:>4}x{h:<4} {culled.model.ngeom:>6} {drawn:>6.0f} {f_bare:>9.1f} {f_plain:>8.1f} {f_cull:>8.1f} "
              f"{f_cull / f_plain:>12.2f} {f_cull / f_bare:>11.2f}")
        bare.close()
        culled.close()
        plain.close()


if __name__ == "__main__":
    main()

"""The 200-seed version of the scene checks: compile, reachability at r = 0.3 m,
ObjectNav categories, byte-identical regeneration. Usage: python bench/scenes.py [--seeds 200]"""

from __future__ import annotations

import argparse
import collections
import os
import sys
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from datagen.world import mjcf, scenegen  # noqa: E402
from datagen.world.navmap import NavMap, components  # noqa: E402
from datagen.world.spec import OBJECTNAV_CATEGORIES  # noqa: E402


def connected(spec, nm) -> bool:
    labels = components(nm.free)
    owners = set()
    for k in range(len(spec.rooms)):
        cells = labels[(nm.rooms == k) & nm.free]
        if cells.size == 0:
            return False
        owners.add(int(np.bincount(cells).argmax()))
    return len(owners) == 1


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, default=200)
    args = ap.parse_args()
    faults = collections.Counter()
    rooms, geoms, t0 = [], [], time.perf_counter()
    for seed in range(args.seeds):
        spec = scenegen.generate(seed)
        xml = mjcf.build(spec)
        model = mujoco.MjModel.from_xml_string(xml)
        geoms.append(model.ngeom)
        rooms.append(len(spec.rooms))
        if not connected(spec, NavMap.build(spec, 0.3)):
            faults["unreachable room at r=0.3"] += 1
        if len({o.category for o in spec.objects} & set(OBJECTNAV_CATEGORIES)) < 4:
            faults["fewer than 4 ObjectNav categories"] += 1
        again = scenegen.generate(seed)
        if again.to_json() != spec.to_json() or mjcf.build(again) != xml:
            faults["not byte-identical"] += 1
    dt = time.perf_counter() - t0
    print(f"{args.seeds} seeds in {dt:.1f} s; rooms per scene {np.bincount(rooms)[3:].tolist()} (3..8); "
          f"geoms mean {np.mean(geoms):.0f}, max {max(geoms)}")
    print("faults:", dict(faults) or "none")
    return 1 if faults else 0


if __name__ == "__main__":
    sys.exit(main())

"""`datagen scenes`: one apartment (or a user's MJCF scene) as MJCF, a map and views."""

from __future__ import annotations

from pathlib import Path

from datagen.cli.args import nonneg_int, pos_int, writable_dir
from datagen.errors import ConfigError
from datagen.world import annotation, preview, scenegen
from datagen.world.embodiment import check_resolution


def add(sub) -> None:
    p = sub.add_parser("scenes", help="generate (or load) a scene and write its MJCF, a map and views",
                       description="Write scene.xml, scene.json, a top-down map.png (rooms, doors, furniture, "
                                   "navigable area) and egocentric view_<k>.png images of one apartment.")
    p.add_argument("--seed", type=nonneg_int, default=0, help="scene seed (default 0)")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--views", type=nonneg_int, default=4, help="number of rendered views, one per room (default 4)")
    p.add_argument("--width", type=pos_int, default=640, help="view width in pixels (default 640)")
    p.add_argument("--height", type=pos_int, default=480, help="view height in pixels (default 480)")
    p.add_argument("--radius", type=float, default=scenegen.MIN_DOOR_RADIUS_M,
                   help=f"robot radius for the navigable area (m, default {scenegen.MIN_DOOR_RADIUS_M})")
    p.add_argument("--scene", type=Path, help="a user MJCF file instead of a generated scene (needs --annotation)")
    p.add_argument("--annotation", type=Path, help="JSON annotation of --scene (rooms, objects)")
    p.set_defaults(run=run)


def run(args) -> int:
    check_resolution(args.width, args.height)
    if args.scene is not None or args.annotation is not None:
        if args.scene is None or args.annotation is None:
            raise ConfigError("--scene and --annotation go together: a user MJCF needs its JSON annotation")
        spec = annotation.load(args.scene, args.annotation)
    else:
        spec = scenegen.generate(args.seed, max_radius=scenegen.radius_for(args.radius))
    writable_dir(args.out)
    paths = preview.write_preview(spec, args.out, radius=args.radius, views=args.views, width=args.width,
                                  height=args.height)
    cats = sorted({o.category for o in spec.objects} - {"door"})
    print(f"scene {spec.seed if spec.seed is not None else spec.source}: {len(spec.rooms)} rooms "
          f"({', '.join(r.type for r in spec.rooms)}), {len(spec.doors)} doors, {len(spec.objects)} objects")
    print(f"  categories: {', '.join(cats)}")
    for path in paths:
        print(f"  wrote {path}")
    return 0

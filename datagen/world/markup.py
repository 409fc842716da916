"""A scene and its humans as plain coloured primitives, for viewers that draw shapes (the
MCAP log's scene and per-step entities). Records only: no viewer format here.

An entity is {"id", "metadata": {key: value}, "cubes" | "cylinders" | "spheres": [{"pos":
(x, y, z), "yaw", "size": (x, y, z) full extents, "rgba"}]}.
"""

from __future__ import annotations

from datagen.world.humans import AVATARS, HUMAN_RADIUS_M, SKIN
from datagen.world.palette import rgba

_SHAPES = {"box": "cubes", "cylinder": "cylinders", "sphere": "spheres"}
_GRAY = (0.6, 0.6, 0.6, 1.0)


def _rgba(name: str) -> tuple[float, float, float, float]:
    try:
        return tuple(rgba(name))
    except KeyError:
        return _GRAY


def _primitives(parts) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {"cubes": [], "cylinders": [], "spheres": []}
    for p in parts:
        if p.material in ("floor", "ceiling"):
            continue
        if p.shape == "box":
            size = (2 * p.size[0], 2 * p.size[1], 2 * p.size[2])
        elif p.shape == "cylinder":
            size = (2 * p.size[0], 2 * p.size[0], 2 * p.size[1])
        else:
            size = (2 * p.size[0],) * 3
        out[_SHAPES.get(p.shape, "spheres")].append({"pos": tuple(p.pos), "yaw": p.yaw, "size": size,
                                                     "rgba": _rgba(p.color)})
    return out


def scene_entities(spec) -> list[dict]:
    """Walls, then every object (named by its id, with category, colour and room)."""
    out = [{"id": "walls", "metadata": {"kind": "walls"}, **_primitives(spec.structure)}]
    for obj in spec.objects:
        out.append({"id": obj.id, "metadata": {"category": obj.category, "color": obj.color, "room": obj.room},
                    **_primitives(obj.parts)})
    return out


def human_entities(tracks: dict, t: int) -> list[dict]:
    """Each human at step t of its track (x, y, yaw per step): a body in its top's colour
    and a head."""
    colors = {a.key: a.top_color for a in AVATARS}
    d = 2 * HUMAN_RADIUS_M
    out = []
    for key, track in sorted(tracks.items()):
        x, y, yaw = track[min(t, len(track) - 1)]
        out.append({"id": f"human/{key}", "metadata": {"avatar": key},
                    "cylinders": [{"pos": (x, y, 0.75), "yaw": yaw, "size": (d, d, 1.5),
                                   "rgba": _rgba(colors.get(key, "gray"))}],
                    "spheres": [{"pos": (x, y, 1.62), "yaw": yaw, "size": (0.24, 0.24, 0.24), "rgba": _rgba(SKIN)}]})
    return out

"""Furniture builders: a category and a generator -> geoms at real sizes, in the object's frame.

Local frame: origin at the footprint centre on the floor, x to the object's right, y to its
front (a couch's seat faces +y), z up. Each builder returns a `Piece`; scenegen places it.
The object's colour is the colour of its main parts (a bed's blanket, a lamp's shade, a
plant's pot), and only parts that really show that colour carry it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from datagen.world.spec import Part, q


@dataclass(frozen=True)
class Piece:
    category: str
    color: str
    material: str
    half_extents: tuple[float, float]
    height: float
    parts: tuple[Part, ...]


def _box(x, y, z, hx, hy, hz, color, material) -> Part:
    return Part("box", (q(x), q(y), q(z)), (q(hx), q(hy), q(hz)), 0.0, color, material)


def _cyl(x, y, z, r, hz, color, material) -> Part:
    return Part("cylinder", (q(x), q(y), q(z)), (q(r), q(hz)), 0.0, color, material)


def _u(rng: np.random.Generator, lo: float, hi: float) -> float:
    return q(rng.uniform(lo, hi))


def _pick(rng: np.random.Generator, options) -> str:
    return str(options[int(rng.integers(len(options)))])


def _legs(hx, hy, h, t, color, material) -> list[Part]:
    return [_box(sx * (hx - t), sy * (hy - t), h / 2, t, t, h / 2, color, material) for sx in (-1, 1) for sy in (-1, 1)]


def chair(rng):
    color = _pick(rng, ["red", "blue", "green", "black", "white", "brown", "yellow", "gray", "orange", "purple"])
    mat = _pick(rng, ["fabric", "wood", "plastic", "leather"])
    hx, hy, seat = _u(rng, 0.22, 0.25), 0.25, 0.45
    parts = _legs(hx, hy, seat - 0.04, 0.02, "steel" if mat == "plastic" else "dark wood", "metal")
    parts += [
        _box(0, 0, seat - 0.02, hx, hy, 0.03, color, mat),
        _box(0, -hy + 0.03, seat + 0.23, hx, 0.025, 0.22, color, mat),
    ]
    return Piece("chair", color, mat, (hx, hy), seat + 0.45, tuple(parts))


def couch(rng):
    color = _pick(rng, ["red", "blue", "green", "gray", "beige", "brown", "black", "purple", "yellow", "white"])
    mat = _pick(rng, ["fabric", "leather"])
    hx, hy = _u(rng, 0.9, 1.2), _u(rng, 0.42, 0.47)
    parts = (
        _box(0, 0.05, 0.21, hx - 0.12, hy - 0.05, 0.21, color, mat),  # seat block
        _box(0, -hy + 0.1, 0.43, hx, 0.1, 0.43, color, mat),  # back
        _box(-hx + 0.1, 0.05, 0.3, 0.1, hy - 0.05, 0.3, color, mat),  # arms
        _box(hx - 0.1, 0.05, 0.3, 0.1, hy - 0.05, 0.3, color, mat),
    )
    return couch_cushions(Piece("couch", color, mat, (hx, hy), 0.86, parts))


def tv(rng):
    color = _pick(rng, ["black", "white", "gray", "red", "blue"])
    hx = _u(rng, 0.5, 0.75)
    h_screen = q(hx * 1.1)
    parts = (
        _box(0, -0.05, 0.25, hx + 0.1, 0.2, 0.25, "dark wood", "wood"),  # low stand
        _box(0, -0.12, 0.5 + 0.1 + h_screen / 2, hx, 0.03, h_screen / 2, color, "plastic"),  # frame
        _box(0, -0.085, 0.5 + 0.1 + h_screen / 2, hx - 0.04, 0.006, h_screen / 2 - 0.04, "screen", "plastic"),
        _box(0, -0.12, 0.55, 0.06, 0.03, 0.05, color, "plastic"),  # neck
    )
    return Piece("tv", color, "plastic", (hx + 0.1, 0.25), 0.6 + h_screen, parts)


def toilet(rng):
    color = _pick(rng, ["white", "white", "beige", "black", "gray"])
    parts = (
        _cyl(0, 0.08, 0.2, 0.19, 0.2, color, "ceramic"),
        _box(0, -0.2, 0.55, 0.2, 0.09, 0.2, color, "ceramic"),
        _cyl(0, 0.08, 0.415, 0.2, 0.015, color, "ceramic"),
    )
    return Piece("toilet", color, "ceramic", (0.21, 0.3), 0.75, parts)


def bed(rng):
    color = _pick(rng, ["red", "blue", "green", "white", "gray", "beige", "purple", "pink", "yellow", "orange"])
    hx, hy = _u(rng, 0.7, 0.9), _u(rng, 1.0, 1.05)
    parts = (
        _box(0, 0, 0.15, hx, hy, 0.15, "dark wood", "wood"),  # frame
        _box(0, 0.04, 0.42, hx - 0.03, hy - 0.07, 0.12, color, "fabric"),  # mattress + blanket
        _box(0, -hy + 0.04, 0.5, hx, 0.04, 0.5, "dark wood", "wood"),  # headboard
        _box(-hx / 2, -hy + 0.3, 0.6, hx / 2 - 0.08, 0.17, 0.06, "white", "fabric"),  # pillows
        _box(hx / 2, -hy + 0.3, 0.6, hx / 2 - 0.08, 0.17, 0.06, "white", "fabric"),
    )
    return Piece("bed", color, "fabric", (hx, hy), 1.0, parts)


def plant(rng):
    color = _pick(rng, ["red", "blue", "white", "black", "brown", "gray", "orange", "yellow"])  # the pot
    r = _u(rng, 0.13, 0.2)
    hp = _u(rng, 0.28, 0.4)
    top = hp + _u(rng, 0.45, 0.9)
    parts = (
        _cyl(0, 0, hp / 2, r, hp / 2, color, "ceramic"),
        _cyl(0, 0, (hp + top) / 2 - 0.1, 0.02, (top - hp) / 2, "dark wood", "wood"),
        Part("sphere", (0.0, 0.0, q(top - r * 1.2)), (q(r * 1.6),), 0.0, "leaf", "foliage"),
        Part("sphere", (q(r * 0.6), 0.0, q(top - r * 2.2)), (q(r * 1.2),), 0.0, "leaf", "foliage"),
    )
    return Piece("plant", color, "ceramic", (q(r * 1.6), q(r * 1.6)), top, parts)


def table(rng, kind: str = "dining"):
    color = _pick(rng, ["brown", "white", "black", "beige", "gray"])
    mat = "wood"
    if kind == "coffee":
        hx, hy, h = _u(rng, 0.45, 0.6), _u(rng, 0.28, 0.35), 0.45
    elif kind == "desk":
        hx, hy, h = _u(rng, 0.6, 0.8), _u(rng, 0.3, 0.38), 0.74
    else:
        hx, hy, h = _u(rng, 0.6, 0.9), _u(rng, 0.4, 0.5), 0.74
    parts = _legs(hx, hy, h - 0.04, 0.025, color, mat) + [_box(0, 0, h - 0.02, hx, hy, 0.02, color, mat)]
    return Piece("table", color, mat, (hx, hy), h, tuple(parts))


def cabinet(rng, tall: bool | None = None):
    color = _pick(rng, ["white", "brown", "gray", "black", "beige", "blue", "green"])
    tall = bool(rng.random() < 0.35) if tall is None else tall
    hx, hy = _u(rng, 0.3, 0.6), _u(rng, 0.22, 0.3)
    h = _u(rng, 1.6, 2.0) if tall else _u(rng, 0.75, 0.95)
    parts = (
        _box(0, 0, h / 2, hx, hy, h / 2, color, "wood"),
        _box(-0.05, hy + 0.01, h * 0.6, 0.01, 0.01, 0.06, "steel", "metal"),
        _box(0.05, hy + 0.01, h * 0.6, 0.01, 0.01, 0.06, "steel", "metal"),
    )
    return Piece("cabinet", color, "wood", (hx, hy), h, parts)


def sink(rng):
    color = _pick(rng, ["white", "gray", "brown", "blue"])  # the cabinet under the basin
    hx, hy = _u(rng, 0.3, 0.45), 0.26
    parts = (
        _box(0, 0, 0.4, hx, hy, 0.4, color, "wood"),
        _box(0, 0.02, 0.84, hx - 0.05, hy - 0.06, 0.05, "porcelain", "ceramic"),
        _cyl(0, -hy + 0.06, 0.96, 0.015, 0.08, "steel", "metal"),
        _box(0, -hy + 0.12, 1.03, 0.012, 0.06, 0.012, "steel", "metal"),
    )
    return Piece("sink", color, "wood", (hx, hy), 1.05, parts)


def fridge(rng):
    color = _pick(rng, ["white", "gray", "black", "red"])
    h = _u(rng, 1.7, 1.9)
    parts = (
        _box(0, 0, h / 2, 0.34, 0.33, h / 2, color, "metal"),
        _box(0.26, 0.34, h * 0.72, 0.015, 0.015, 0.18, "steel", "metal"),
        _box(0.26, 0.34, h * 0.3, 0.015, 0.015, 0.12, "steel", "metal"),
    )
    return Piece("fridge", color, "metal", (0.35, 0.34), h, parts)


def lamp(rng):
    color = _pick(rng, ["white", "beige", "yellow", "red", "blue", "black", "green"])  # the shade
    h = _u(rng, 1.4, 1.7)
    parts = (
        _cyl(0, 0, 0.015, 0.15, 0.015, "steel", "metal"),
        _cyl(0, 0, h / 2, 0.015, h / 2, "steel", "metal"),
        _cyl(0, 0, h - 0.1, 0.2, 0.13, color, "fabric"),
    )
    return Piece("lamp", color, "fabric", (0.2, 0.2), h + 0.03, parts)


def shelf(rng):
    color = _pick(rng, ["white", "brown", "black", "beige", "gray"])
    hx, hy, h = _u(rng, 0.4, 0.6), 0.17, _u(rng, 1.4, 1.9)
    parts = [
        _box(-hx + 0.015, 0, h / 2, 0.015, hy, h / 2, color, "wood"),
        _box(hx - 0.015, 0, h / 2, 0.015, hy, h / 2, color, "wood"),
        _box(0, -hy + 0.01, h / 2, hx, 0.01, h / 2, color, "wood"),
    ]
    n = 4
    book_colors = ["red", "blue", "green", "yellow", "orange", "purple", "white", "black"]
    for k in range(n):
        z = 0.05 + k * (h - 0.1) / (n - 1)
        parts.append(_box(0, 0, z, hx - 0.03, hy, 0.015, color, "wood"))
        if k < n - 1:
            bw = _u(rng, 0.15, hx - 0.1)
            parts.append(_box(_u(rng, -hx + 0.05 + bw, hx - 0.05 - bw) if hx - 0.05 - bw > -hx + 0.05 + bw else 0,
                              0.02, z + 0.13, bw, hy - 0.04, 0.11, _pick(rng, book_colors), "plastic"))
    return Piece("shelf", color, "wood", (hx, hy), h, tuple(parts))


def rug(rng, hx: float, hy: float):
    color = _pick(rng, ["red", "blue", "green", "beige", "gray", "purple", "orange"])
    return Piece("rug", color, "fabric", (q(hx), q(hy)), 0.01, (_box(0, 0, 0.005, hx, hy, 0.005, color, "fabric"),))


def picture(rng):
    """A framed painting hung between 1.45 m and 2 m, above the robot's height slab."""
    color = _pick(rng, ["red", "blue", "green", "yellow", "orange", "purple", "pink"])  # the canvas
    hx, hz = _u(rng, 0.25, 0.5), _u(rng, 0.2, 0.3)
    zc = q(1.45 + hz + 0.03)
    parts = (
        _box(0, 0, zc, hx + 0.03, 0.015, hz + 0.03, _pick(rng, ["black", "brown", "white"]), "wood"),
        _box(0, 0.012, zc, hx, 0.006, hz, color, "fabric"),
    )
    return Piece("picture", color, "fabric", (q(hx + 0.03), 0.02), q(zc + hz + 0.03), parts)


def couch_cushions(piece: Piece) -> Piece:
    """Two back cushions in the couch's colour, so it reads as a couch and not as a block."""
    hx, hy = piece.half_extents
    cush = tuple(_box(sx * (hx - 0.2) / 2, -hy + 0.28, 0.62, (hx - 0.25) / 2, 0.07, 0.17, piece.color, piece.material)
                 for sx in (-1, 1))
    return Piece(piece.category, piece.color, piece.material, piece.half_extents, piece.height, piece.parts + cush)


BUILDERS = {
    "chair": chair, "couch": couch, "tv": tv, "toilet": toilet, "bed": bed, "plant": plant,
    "table": table, "cabinet": cabinet, "sink": sink, "fridge": fridge, "lamp": lamp, "shelf": shelf, "picture": picture,
}

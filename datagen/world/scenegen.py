"""seed -> SceneSpec: procedural multi-room apartments.

The floor plan is a binary space partition of a rectangle into 3-8 rooms of 2.5-6 m a side;
rooms that share a wall are joined by doors along a random spanning tree (so every room is
reachable) plus a few extra doors. Furniture follows room-type priors, against walls or in
free space, and a placement is kept only if every room stays reachable for the largest
robot radius. Every coordinate is quantized (`spec.q`) so the same seed gives the same
bytes on every machine.
"""

from __future__ import annotations

import math

import numpy as np

from datagen.errors import ConfigError
from datagen.rng import make_rng
from datagen.world import furniture, navmap
from datagen.world.palette import WALL_PAINTS
from datagen.world.spec import Door, Light, Part, Room, SceneObject, SceneSpec, q

WALL_HALF_M = 0.05  # each room's wall is 5 cm thick on its own side of the dividing line
JAMB_M = 0.05
DOOR_HEIGHT_M = 2.05
ROOM_SIDE_M = (2.5, 6.0)
MAX_SEED = 2**63 - 1

# Splits: disjoint seed ranges.
SPLITS = {"train": (0, 1_000_000), "val": (1_000_000, 1_100_000), "test": (1_100_000, 1_200_000)}

# Room-type priors: (what, where, min count, max count, probability of any at all).
PRIORS: dict[str, list[tuple[str, str, int, int, float]]] = {
    "living room": [("picture", "wall", 1, 2, 0.8), ("rug", "center", 1, 1, 0.6), ("tv", "wall", 1, 1, 1.0), ("couch", "opposite:tv", 1, 1, 1.0),
                    ("table:coffee", "center", 1, 1, 0.7), ("chair", "corner", 1, 2, 0.6), ("plant", "corner", 1, 2, 0.9),
                    ("lamp", "corner", 1, 1, 0.5), ("shelf", "wall", 1, 1, 0.5)],
    "kitchen": [("picture", "wall", 1, 2, 0.8), ("fridge", "corner", 1, 1, 1.0), ("sink", "wall", 1, 1, 1.0), ("cabinet:low", "wall", 1, 3, 1.0),
                ("table:dining", "center", 1, 1, 0.6), ("chair", "around:table", 2, 4, 1.0), ("plant", "corner", 1, 1, 0.4)],
    "bedroom": [("picture", "wall", 1, 2, 0.8), ("bed", "wall", 1, 1, 1.0), ("rug", "free", 1, 1, 0.4), ("cabinet", "wall", 1, 2, 0.9),
                ("lamp", "corner", 1, 1, 0.5), ("chair", "corner", 1, 1, 0.4), ("plant", "corner", 1, 1, 0.5),
                ("tv", "opposite:bed", 1, 1, 0.25)],
    "bathroom": [("toilet", "wall", 1, 1, 1.0), ("sink", "wall", 1, 1, 1.0), ("cabinet:low", "wall", 1, 1, 0.4),
                 ("plant", "corner", 1, 1, 0.3)],
    "office": [("picture", "wall", 1, 2, 0.8), ("table:desk", "wall", 1, 1, 1.0), ("chair", "front:table", 1, 1, 1.0), ("shelf", "wall", 1, 2, 0.9),
               ("plant", "corner", 1, 1, 0.6), ("lamp", "corner", 1, 1, 0.4), ("cabinet", "wall", 1, 1, 0.4)],
    "dining room": [("picture", "wall", 1, 2, 0.8), ("rug", "center", 1, 1, 0.4), ("table:dining", "center", 1, 1, 1.0), ("chair", "around:table", 2, 6, 1.0),
                    ("cabinet", "wall", 1, 1, 0.6), ("plant", "corner", 1, 2, 0.8), ("lamp", "corner", 1, 1, 0.3)],
    "hallway": [("picture", "wall", 1, 2, 0.8), ("rug", "center", 1, 1, 0.5), ("cabinet:low", "wall", 1, 1, 0.5), ("plant", "corner", 1, 2, 0.7),
                ("shelf", "wall", 1, 1, 0.3)],
}

FLOOR_BY_ROOM = {
    "living room": ["oak planks", "walnut planks", "beige carpet"], "kitchen": ["white tiles", "gray tiles"],
    "bedroom": ["beige carpet", "blue carpet", "oak planks"], "bathroom": ["white tiles", "gray tiles"],
    "hallway": ["oak planks", "walnut planks"], "office": ["walnut planks", "blue carpet", "oak planks"],
    "dining room": ["oak planks", "walnut planks", "gray tiles"],
}


def split_seed(split: str, index: int) -> int:
    """The scene seed of the `index`-th scene of a split (splits never share a scene)."""
    if split not in SPLITS:
        raise ConfigError(f"unknown split {split!r}; use one of {', '.join(SPLITS)}")
    lo, hi = SPLITS[split]
    return lo + index % (hi - lo)


MIN_DOOR_RADIUS_M = 0.3  # doorways are cut for at least this robot, whatever the run's radius


def radius_for(top_radius: float) -> float:
    """The robot radius a scene is generated for when the largest robot is `top_radius`."""
    return max(MIN_DOOR_RADIUS_M, top_radius)


def generate(seed: int, max_radius: float = MIN_DOOR_RADIUS_M, n_rooms: int | None = None) -> SceneSpec:
    """The apartment of `seed`. Doorways are at least 2 * max_radius + 0.25 m wide."""
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or not 0 <= int(seed) <= MAX_SEED:
        raise ConfigError(f"scene seed must be an integer in [0, {MAX_SEED}], got {seed!r}")
    if not 0.05 <= max_radius <= 0.6:
        raise ConfigError(f"max robot radius must be in [0.05, 0.6] m, got {max_radius}")
    rng = make_rng("scene", int(seed))
    n = int(n_rooms) if n_rooms is not None else int(rng.integers(3, 9))
    if not 3 <= n <= 8:
        raise ConfigError(f"rooms per scene must be 3-8, got {n}")
    rects = _layout(rng, n)
    types = _room_types(rng, rects)
    ceiling = q(rng.uniform(2.5, 2.8))
    rooms = tuple(
        Room(f"room{k}", types[k], ((r[0], r[1]), (r[2], r[1]), (r[2], r[3]), (r[0], r[3])),
             floor=_choice(rng, FLOOR_BY_ROOM[types[k]]), wall_paint=_choice(rng, list(WALL_PAINTS)))
        for k, r in enumerate(rects))
    door_w_min = max(0.85, 2 * max_radius + 0.25)
    doors = _doors(rng, rects, types, door_w_min)
    structure = _structure(rooms, doors, ceiling)
    door_objects = [_door_frame(rng, k, d, ceiling) for k, d in enumerate(doors)]
    lights = tuple(Light((q(r.center[0]), q(r.center[1]), q(ceiling - 0.35)), 0.55) for r in rooms)
    spec = SceneSpec(int(seed), rooms, tuple(door_objects), doors, structure, lights, ceiling)
    objects = _furnish(rng, spec, rects, max_radius)
    return SceneSpec(int(seed), rooms, tuple(door_objects) + tuple(objects), doors, structure, lights, ceiling)


def _choice(rng, options):
    return options[int(rng.integers(len(options)))]


def _snap(v: float, step: float = 0.05) -> float:
    return q(round(v / step) * step)


# -- floor plan ----------------------------------------------------------------------------
def _layout(rng, n: int) -> list[tuple[float, float, float, float]]:
    lo, hi = ROOM_SIDE_M
    for _ in range(1000):
        area = n * rng.uniform(11.0, 21.0)
        aspect = rng.uniform(1.0, 1.7)
        w = _snap(math.sqrt(area * aspect))
        h = _snap(area / w)
        rects = [(0.0, 0.0, w, h)]
        while len(rects) < n:
            order = sorted(range(len(rects)), key=lambda k: (-(rects[k][2] - rects[k][0]) * (rects[k][3] - rects[k][1]), k))
            for k in order:
                x0, y0, x1, y1 = rects[k]
                along_x = (x1 - x0) >= (y1 - y0)
                length = (x1 - x0) if along_x else (y1 - y0)
                if length < 2 * lo:
                    continue
                t = _snap(rng.uniform(max(lo, 0.35 * length), min(length - lo, 0.65 * length)))
                if along_x:
                    a, b = (x0, y0, q(x0 + t), y1), (q(x0 + t), y0, x1, y1)
                else:
                    a, b = (x0, y0, x1, q(y0 + t)), (x0, q(y0 + t), x1, y1)
                rects[k:k + 1] = [a, b]
                break
            else:
                break
        sides = [s for r in rects for s in (r[2] - r[0], r[3] - r[1])]
        if len(rects) == n and min(sides) >= lo - 1e-9 and max(sides) <= hi + 1e-9:
            return rects
    raise RuntimeError("floor plan sampling failed")  # unreachable for n in 3..8


def _room_types(rng, rects) -> list[str]:
    n = len(rects)
    area = [(r[2] - r[0]) * (r[3] - r[1]) for r in rects]
    order = sorted(range(n), key=lambda k: (-area[k], k))
    types: list[str | None] = [None] * n
    types[order[0]] = "living room"
    types[order[-1]] = "bathroom"
    rest = order[1:-1]
    wanted = ["bedroom", "kitchen"] if n >= 4 else ["bedroom"]
    for k, t in zip(rest, wanted):
        types[k] = t
    for k in rest[len(wanted):]:
        w, h = rects[k][2] - rects[k][0], rects[k][3] - rects[k][1]
        elongated = max(w, h) / min(w, h) >= 1.7
        options = ["bedroom", "office", "dining room"] + (["hallway", "hallway"] if elongated else [])
        fresh = [t for t in options if t not in types]
        types[k] = _choice(rng, fresh or options)
    return [str(t) for t in types]


def _shared_walls(rects, min_len: float):
    """(i, j, axis, line, lo, hi) for every pair of rooms sharing a wall segment of min_len."""
    out = []
    for i in range(len(rects)):
        for j in range(i + 1, len(rects)):
            a, b = rects[i], rects[j]
            for line_a, line_b, axis in ((a[2], b[0], "y"), (a[0], b[2], "y"), (a[3], b[1], "x"), (a[1], b[3], "x")):
                if abs(line_a - line_b) > 1e-6:
                    continue
                lo, hi = (max(a[1], b[1]), min(a[3], b[3])) if axis == "y" else (max(a[0], b[0]), min(a[2], b[2]))
                if hi - lo >= min_len:
                    out.append((i, j, axis, line_a, lo, hi))
    return out


def _doors(rng, rects, types, width_min: float) -> tuple[Door, ...]:
    width_max = max(1.0, width_min)
    corner_m = 0.3
    walls = _shared_walls(rects, width_max + 2 * JAMB_M + 2 * corner_m)
    living = types.index("living room")
    tree, chosen = {living}, []
    remaining = list(range(len(walls)))
    while len(tree) < len(rects):
        frontier = [w for w in remaining if (walls[w][0] in tree) != (walls[w][1] in tree)]
        leafy = [w for w in frontier if types[walls[w][0] if walls[w][0] in tree else walls[w][1]] != "bathroom"]
        pool = leafy or frontier
        if not pool:
            raise RuntimeError("disconnected floor plan")  # a BSP partition is always connected
        w = pool[int(rng.integers(len(pool)))]
        chosen.append(w)
        remaining.remove(w)
        tree |= {walls[w][0], walls[w][1]}
    for w in remaining:
        i, j = walls[w][0], walls[w][1]
        if "bathroom" not in (types[i], types[j]) and rng.random() < 0.3:
            chosen.append(w)
    doors = []
    for k, w in enumerate(sorted(chosen)):
        i, j, axis, line, lo, hi = walls[w]
        width = q(rng.uniform(width_min, width_max))
        half = width / 2 + JAMB_M + corner_m
        s = q(rng.uniform(lo + half, hi - half))
        center = (s, line) if axis == "x" else (line, s)
        doors.append(Door(f"door{k}", (f"room{i}", f"room{j}"), (q(center[0]), q(center[1])), width, axis))
    return tuple(doors)


def _room_edges(rect):
    """(axis, line, lo, hi, inward normal) for the four walls of a room."""
    x0, y0, x1, y1 = rect
    return [("x", y0, x0, x1, (0.0, 1.0)), ("y", x1, y0, y1, (-1.0, 0.0)),
            ("x", y1, x0, x1, (0.0, -1.0)), ("y", x0, y0, y1, (1.0, 0.0))]


def _structure(rooms, doors, ceiling: float) -> tuple[Part, ...]:
    parts: list[Part] = []
    for room in rooms:
        (x0, y0), _, (x1, y1), _ = room.polygon
        cx, cy, hx, hy = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) / 2, (y1 - y0) / 2
        parts.append(Part("box", (q(cx), q(cy), -0.025), (q(hx), q(hy), 0.025), 0.0, room.floor, "floor", room.id))
        parts.append(Part("box", (q(cx), q(cy), q(ceiling + 0.025)), (q(hx), q(hy), 0.025), 0.0, "ceiling", "ceiling", room.id))
        parts.append(Part("cylinder", (q(cx), q(cy), q(ceiling - 0.03)), (0.22, 0.03), 0.0, "lampshade", "ceiling", room.id))
        for axis, line, lo, hi, normal in _room_edges((x0, y0, x1, y1)):
            gaps = sorted((d.center[0] if axis == "x" else d.center[1], d.width / 2 + JAMB_M) for d in doors
                          if d.axis == axis and abs((d.center[1] if axis == "x" else d.center[0]) - line) < 1e-6
                          and lo < (d.center[0] if axis == "x" else d.center[1]) < hi)
            pieces, start = [], lo
            for c, half in gaps:
                pieces.append((start, c - half))
                start = c + half
            pieces.append((start, hi))
            off = line + WALL_HALF_M / 2 * (normal[1] if axis == "x" else normal[0])
            for a, b in pieces:
                if b - a < 1e-6:
                    continue
                mid, half_len = (a + b) / 2, (b - a) / 2
                pos = (mid, off) if axis == "x" else (off, mid)
                size = (half_len, WALL_HALF_M / 2) if axis == "x" else (WALL_HALF_M / 2, half_len)
                parts.append(Part("box", (q(pos[0]), q(pos[1]), q(ceiling / 2)), (q(size[0]), q(size[1]), q(ceiling / 2)),
                                  0.0, room.wall_paint, "paint", room.id))
    return tuple(parts)


def _door_frame(rng, k: int, door: Door, ceiling: float) -> SceneObject:
    color = _choice(rng, ["white", "brown"])
    mat = "wood"
    half_w = door.width / 2 + JAMB_M / 2
    depth = WALL_HALF_M + 0.02
    top = DOOR_HEIGHT_M
    local = [
        Part("box", (q(-half_w), 0.0, q(top / 2)), (JAMB_M / 2, depth, q(top / 2)), 0.0, color, mat),
        Part("box", (q(half_w), 0.0, q(top / 2)), (JAMB_M / 2, depth, q(top / 2)), 0.0, color, mat),
        Part("box", (0.0, 0.0, q((top + ceiling) / 2)), (q(door.width / 2 + JAMB_M), depth, q((ceiling - top) / 2)), 0.0,
             color, mat),
    ]
    yaw = 0.0 if door.axis == "x" else math.pi / 2
    parts = tuple(_to_world(p, door.center, yaw) for p in local)
    return SceneObject(f"door_{k}", "door", door.rooms[0], color, mat, door.center, q(yaw),
                       (q(door.width / 2 + JAMB_M), q(depth)), DOOR_HEIGHT_M, parts)


def _to_world(part: Part, pos, yaw: float) -> Part:
    c, s = math.cos(yaw), math.sin(yaw)
    x, y, z = part.pos
    return Part(part.shape, (q(pos[0] + c * x - s * y), q(pos[1] + s * x + c * y), z), part.size,
                q(part.yaw + yaw), part.color, part.material)


# -- furniture -----------------------------------------------------------------------------
def _yaw_for(normal) -> float:
    """Yaw that turns an object's front (+y local) to `normal`."""
    return q(math.atan2(-normal[0], normal[1]))


def _aabb(pos, half, yaw):
    quarter = round(yaw / (math.pi / 2)) % 2
    hx, hy = (half[1], half[0]) if quarter else half
    return (pos[0] - hx, pos[1] - hy, pos[0] + hx, pos[1] + hy)


def _overlap(a, b, margin: float) -> bool:
    return a[0] < b[2] + margin and b[0] < a[2] + margin and a[1] < b[3] + margin and b[1] < a[3] + margin


class _Placer:
    """Tries candidate placements and keeps those that leave every room reachable."""

    def __init__(self, spec: SceneSpec, rects, max_radius: float):
        self.spec, self.rects, self.radius = spec, rects, max_radius
        self.occ, self.frame = navmap.occupancy(spec)
        self.free = navmap.inflate(navmap.clearance(self.occ, self.frame.cell), max_radius, self.frame.cell)
        self.room_grid = navmap.room_raster(spec, self.frame)
        self.door_cells = [self.frame.to_cell(*d.center) for d in spec.doors]
        self.boxes: list[tuple[int, tuple]] = []  # (room index, aabb) of solid furniture
        self.keepout = []
        for d in spec.doors:
            along, across = d.width / 2 + 0.3, 0.95
            hx, hy = (along, across) if d.axis == "x" else (across, along)
            self.keepout.append((d.center[0] - hx, d.center[1] - hy, d.center[0] + hx, d.center[1] + hy))
        self.objects: list[SceneObject] = []
        self.tall: list[tuple[int, tuple]] = []  # furniture reaching above 1.4 m
        self.counts: dict[str, int] = {}

    def fits(self, room_k: int, box, margin: float = 0.08, solid: bool = True) -> bool:
        x0, y0, x1, y1 = self.rects[room_k]
        inset = WALL_HALF_M + 0.005
        if box[0] < x0 + inset or box[1] < y0 + inset or box[2] > x1 - inset or box[3] > y1 - inset:
            return False
        if any(_overlap(box, k, 0.0) for k in self.keepout):
            return False
        if solid:
            return not any(_overlap(box, b, margin) for r, b in self.boxes if r == room_k)
        return True

    def _free_without(self, parts) -> np.ndarray:
        """The robot's free cells once `parts` stand too. Only cells within the inflation
        radius of a new part change, so the distance transform runs on that window alone:
        free after = free before, and farther than the radius from every new cell."""
        new = np.zeros_like(self.occ)
        navmap.draw_parts(new, self.frame, parts)
        ii, jj = np.nonzero(new)
        if len(ii) == 0:
            return self.free
        pad = int(math.ceil((self.radius + 0.5 * self.frame.cell) / self.frame.cell)) + 2
        i0, j0 = max(int(ii.min()) - pad, 0), max(int(jj.min()) - pad, 0)
        i1, j1 = int(ii.max()) + pad + 1, int(jj.max()) + pad + 1
        free = self.free.copy()
        free[i0:i1, j0:j1] &= navmap.inflate(navmap.clearance(new[i0:i1, j0:j1], self.frame.cell), self.radius,
                                             self.frame.cell)
        return free

    def reachable_with(self, free: np.ndarray) -> bool:
        labels = navmap.components(free)
        door_labels = {int(labels[i, j]) for i, j in self.door_cells}
        if len(door_labels) != 1 or 0 in door_labels:
            return False
        main = labels == door_labels.pop()
        rooms = self.room_grid.astype(np.int64) + 1  # 0: outside every room
        in_room = np.bincount(rooms[free], minlength=len(self.rects) + 1)[1:]
        in_main = np.bincount(rooms[main], minlength=len(self.rects) + 1)[1:]
        return not np.any((in_room > 0) & (in_main < 0.9 * in_room))

    def add(self, room_k: int, piece: furniture.Piece, pos, yaw: float, margin: float = 0.08) -> SceneObject | None:
        pos = (q(pos[0]), q(pos[1]))
        box = _aabb(pos, piece.half_extents, yaw)
        solid = piece.category not in ("rug", "picture")
        if not self.fits(room_k, box, margin, solid):
            return None
        if piece.category == "picture" and any(_overlap(box, b, 0.1) for r, b in self.tall if r == room_k):
            return None  # nothing hangs behind a wardrobe
        if piece.height > 1.4:
            self.tall.append((room_k, box))
        parts = tuple(_to_world(p, pos, yaw) for p in piece.parts)
        if solid:
            free = self._free_without(parts)
            if not self.reachable_with(free):
                return None
        k = self.counts.get(piece.category, 0)
        self.counts[piece.category] = k + 1
        obj = SceneObject(f"{piece.category}_{k}", piece.category, self.spec.rooms[room_k].id, piece.color,
                          piece.material, pos, q(yaw), piece.half_extents, piece.height, parts)
        if solid:
            navmap.draw_parts(self.occ, self.frame, parts)
            self.free = free
            self.boxes.append((room_k, box))
        self.objects.append(obj)
        return obj


def _build(rng, what: str) -> furniture.Piece:
    name, _, variant = what.partition(":")
    if name == "table":
        return furniture.table(rng, variant or "dining")
    if name == "cabinet":
        return furniture.cabinet(rng, tall=False if variant == "low" else None)
    return furniture.BUILDERS[name](rng)


def _furnish(rng, spec: SceneSpec, rects, max_radius: float) -> list[SceneObject]:
    placer = _Placer(spec, rects, max_radius)
    for k, room in enumerate(spec.rooms):
        placed: dict[str, SceneObject] = {}
        for what, where, lo, hi, prob in PRIORS[room.type]:
            if rng.random() >= prob:
                continue
            count = int(rng.integers(lo, hi + 1))
            tries = 80 if prob >= 1.0 else 25  # a bedroom without a bed is not a bedroom
            for _ in range(count):
                obj = _place_one(rng, placer, k, what, where, placed, tries)
                if obj is not None:
                    placed.setdefault(what.partition(":")[0], obj)
    return placer.objects


def _place_one(rng, placer: _Placer, k: int, what: str, where: str, placed, tries: int) -> SceneObject | None:
    rect = placer.rects[k]
    edges = _room_edges(rect)
    kind, _, ref = where.partition(":")
    if kind in ("opposite", "around", "front") and ref not in placed:
        kind = "wall" if kind == "opposite" else ""
        if not kind:
            return None
    for attempt in range(tries):
        if kind == "opposite" and attempt == 10:
            kind = "wall"
        if what == "rug":
            w, h = rect[2] - rect[0], rect[3] - rect[1]
            piece = furniture.rug(rng, q(rng.uniform(0.25, 0.35) * w), q(rng.uniform(0.25, 0.35) * h))
        else:
            piece = _build(rng, what)
        hx, hy = piece.half_extents
        if kind in ("wall", "corner", "opposite"):
            if kind == "opposite":
                ref_obj = placed[ref]
                e = min(range(4), key=lambda t: abs(_yaw_diff(_yaw_for(edges[t][4]), ref_obj.yaw + math.pi)))
            else:
                e = int(rng.integers(4))
            axis, line, lo, hi, normal = edges[e]
            inset = WALL_HALF_M + 0.01
            if hi - lo < 2 * hx + 2 * inset:
                continue
            if kind == "corner":
                s = (lo + inset + hx) if rng.random() < 0.5 else (hi - inset - hx)
            else:
                s = rng.uniform(lo + inset + hx, hi - inset - hx)
            depth = line + (inset + hy) * (normal[1] if axis == "x" else normal[0])
            pos = (s, depth) if axis == "x" else (depth, s)
            obj = placer.add(k, piece, pos, _yaw_for(normal))
        elif kind == "center":
            cx, cy = (rect[0] + rect[2]) / 2, (rect[1] + rect[3]) / 2
            yaw = (math.pi / 2) * int(rng.integers(2)) if attempt < 20 else 0.0
            pos = (cx + rng.uniform(-0.3, 0.3), cy + rng.uniform(-0.3, 0.3))
            obj = placer.add(k, piece, pos, q(yaw))
        elif kind == "free":
            pos = (rng.uniform(rect[0] + 0.6, rect[2] - 0.6), rng.uniform(rect[1] + 0.6, rect[3] - 0.6))
            obj = placer.add(k, piece, pos, q((math.pi / 2) * int(rng.integers(4))))
        elif kind in ("around", "front"):
            table = placed[ref]
            side = int(rng.integers(2)) if kind == "around" else 1
            if kind == "around" and attempt >= 4:
                side = int(rng.integers(4))
            # side 0/1: behind/in front of the table (local -y/+y); 2/3: its left/right ends
            lx, ly = [(0, -1), (0, 1), (-1, 0), (1, 0)][side]
            dist = (table.half_extents[1] if ly else table.half_extents[0]) + hy * 0.6
            slide = rng.uniform(-0.5, 0.5) * max(table.half_extents[0] - hx, 0) if ly else 0.0
            c, s_ = math.cos(table.yaw), math.sin(table.yaw)
            ox, oy = lx * dist + (slide if ly else 0), ly * dist
            pos = (table.pos[0] + c * ox - s_ * oy, table.pos[1] + s_ * ox + c * oy)
            # the chair faces the table: its front points from the chair to the table
            yaw = math.atan2(-(table.pos[0] - pos[0]), table.pos[1] - pos[1])
            yaw = q(round(yaw / (math.pi / 2)) * (math.pi / 2))
            obj = placer.add(k, piece, pos, yaw, margin=0.03)
        else:
            return None
        if obj is not None:
            return obj
    return None


def _yaw_diff(a: float, b: float) -> float:
    return (a - b + math.pi) % (2 * math.pi) - math.pi

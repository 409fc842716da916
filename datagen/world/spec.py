"""SceneSpec: everything datagen knows about an apartment, as plain frozen data.

A SceneSpec comes from `scenegen.generate(seed)` or from a user's MJCF plus JSON annotation
(`annotation.load`). It is the one source for the MJCF (`mjcf.py`), the navmap
(`navmap.py`) and the language that names rooms and objects. Units: metres and radians.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field

ROOM_TYPES = ("living room", "kitchen", "bedroom", "bathroom", "hallway", "office", "dining room")
OBJECTNAV_CATEGORIES = ("chair", "couch", "tv", "toilet", "bed", "plant")
LANDMARK_CATEGORIES = ("table", "cabinet", "sink", "fridge", "lamp", "shelf", "rug", "picture", "door")
CATEGORIES = OBJECTNAV_CATEGORIES + LANDMARK_CATEGORIES


@dataclass(frozen=True)
class Part:
    """One MuJoCo geom. `size` follows MuJoCo: box half extents, cylinder (radius, half height)."""

    shape: str  # "box" | "cylinder" | "sphere"
    pos: tuple[float, float, float]
    size: tuple[float, ...]
    yaw: float = 0.0
    color: str = "gray"
    material: str = "plastic"
    room: str = ""  # the room a wall, floor or ceiling belongs to (objects carry their own)

    @property
    def z_range(self) -> tuple[float, float]:
        half = self.size[2] if self.shape == "box" else self.size[1] if self.shape == "cylinder" else self.size[0]
        return self.pos[2] - half, self.pos[2] + half


@dataclass(frozen=True)
class Room:
    id: str
    type: str
    polygon: tuple[tuple[float, float], ...]  # counter-clockwise, metres
    floor: str = "oak planks"
    wall_paint: str = "white"

    @property
    def center(self) -> tuple[float, float]:
        xs, ys = zip(*self.polygon)
        return (sum(xs) / len(xs), sum(ys) / len(ys))

    @property
    def area(self) -> float:
        pts = self.polygon
        return 0.5 * abs(sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(pts, pts[1:] + pts[:1])))


@dataclass(frozen=True)
class SceneObject:
    """A piece of furniture or a landmark: a footprint rectangle plus the geoms that draw it."""

    id: str
    category: str
    room: str  # Room.id
    color: str
    material: str
    pos: tuple[float, float]  # footprint centre
    yaw: float  # the object's front faces (-sin yaw, cos yaw)
    half_extents: tuple[float, float]  # footprint half width (local x) and half depth (local y)
    height: float
    parts: tuple[Part, ...] = ()

    def footprint(self) -> tuple[tuple[float, float], ...]:
        """Corners of the footprint rectangle in world coordinates."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        hx, hy = self.half_extents
        out = []
        for lx, ly in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)):
            out.append((self.pos[0] + c * lx - s * ly, self.pos[1] + s * lx + c * ly))
        return tuple(out)

    def distance_to(self, x: float, y: float) -> float:
        """Euclidean distance from (x, y) to the footprint (0 inside): success radii use this."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx, dy = x - self.pos[0], y - self.pos[1]
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        ex = max(abs(lx) - self.half_extents[0], 0.0)
        ey = max(abs(ly) - self.half_extents[1], 0.0)
        return math.hypot(ex, ey)


@dataclass(frozen=True)
class Door:
    id: str
    rooms: tuple[str, str]
    center: tuple[float, float]
    width: float  # clear opening between the jambs
    axis: str  # "x": the wall runs along x (you pass through along y); "y": the reverse


@dataclass(frozen=True)
class Light:
    pos: tuple[float, float, float]
    diffuse: float = 0.6


@dataclass(frozen=True)
class SceneSpec:
    seed: int | None
    rooms: tuple[Room, ...]
    objects: tuple[SceneObject, ...]
    doors: tuple[Door, ...] = ()
    structure: tuple[Part, ...] = ()  # walls, floors, ceilings: drawn, and solid where tall enough
    lights: tuple[Light, ...] = ()
    ceiling_height: float = 2.6
    source: str = "scenegen"  # "scenegen" | path of a user's MJCF
    user_mjcf: str | None = field(default=None, repr=False)  # the user's XML text, if any

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        xs = [x for r in self.rooms for x, _ in r.polygon]
        ys = [y for r in self.rooms for _, y in r.polygon]
        return min(xs), min(ys), max(xs), max(ys)

    def room(self, room_id: str) -> Room:
        for r in self.rooms:
            if r.id == room_id:
                return r
        raise KeyError(room_id)

    def object(self, object_id: str) -> SceneObject:
        for o in self.objects:
            if o.id == object_id:
                return o
        raise KeyError(object_id)

    def objects_of(self, category: str) -> list[SceneObject]:
        return [o for o in self.objects if o.category == category]

    def to_json(self) -> str:
        """Canonical JSON: the byte-identical form determinism tests compare."""
        return json.dumps(dataclasses.asdict(self), sort_keys=True, separators=(",", ":"))


def q(v: float) -> float:
    """Quantize a coordinate to 0.1 mm so scenes are byte-identical across machines (plain
    IEEE arithmetic: a scene's thousands of calls take under half of what round(v, 4) would)."""
    v = float(v)
    if not -1e9 < v < 1e9:  # inf, nan, absurd sizes: left to the validators that reject them
        return round(v, 4) + 0.0
    return round(v * 10000.0) / 10000.0 + 0.0

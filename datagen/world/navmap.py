"""The navigation map: occupancy of the robot's height slab, inflation, reachability, geodesics.

Everything an expert may know about the world goes through this module. Grid rows are y,
columns are x; cell (i, j) has its centre at (x0 + (j + .5) * cell, y0 + (i + .5) * cell).
Rasterization is conservative (a cell any solid touches is occupied) and a cell is free
for a robot of radius r when its centre is farther than r + cell / 2 from every occupied
cell centre, so a robot standing anywhere in a free cell keeps at least r - cell from solids.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np
import skfmm

from datagen.world.spec import Part, SceneObject, SceneSpec

CELL_M = 0.05
SLAB_M = (0.03, 1.4)  # the robot's height slab: rugs below it are not obstacles, lintels above
MARGIN_M = 0.5
_SHIFT = 4  # fillPoly sub-pixel bits


@dataclass(frozen=True)
class GridFrame:
    """Where a grid lies in the world."""

    x0: float
    y0: float
    cell: float
    shape: tuple[int, int]  # (rows, cols)

    @classmethod
    def around(cls, bounds: tuple[float, float, float, float], cell: float = CELL_M) -> "GridFrame":
        x0, y0 = bounds[0] - MARGIN_M, bounds[1] - MARGIN_M
        cols = int(math.ceil((bounds[2] + MARGIN_M - x0) / cell))
        rows = int(math.ceil((bounds[3] + MARGIN_M - y0) / cell))
        return cls(x0, y0, cell, (rows, cols))

    def to_cell(self, x: float, y: float) -> tuple[int, int]:
        return int(math.floor((y - self.y0) / self.cell)), int(math.floor((x - self.x0) / self.cell))

    def to_world(self, i: int, j: int) -> tuple[float, float]:
        return self.x0 + (j + 0.5) * self.cell, self.y0 + (i + 0.5) * self.cell

    def inside(self, i: int, j: int) -> bool:
        return 0 <= i < self.shape[0] and 0 <= j < self.shape[1]


def cell_index(v: np.ndarray, origin: float, cell: float, lo: int, hi: int) -> np.ndarray:
    """floor((v - origin) / cell) as int64, clamped to [lo, hi]. (np.clip's Python wrapper
    costs more than the work itself on the dozen points an expert asks about per step.)"""
    return np.minimum(np.maximum(np.floor((v - origin) / cell).astype(np.int64), lo), hi)


def part_outline(part: Part) -> np.ndarray | tuple[float, float, float]:
    """A box's footprint corners (4x2), or (x, y, r) for round parts."""
    if part.shape == "box":
        c, s = math.cos(part.yaw), math.sin(part.yaw)
        hx, hy = part.size[0], part.size[1]
        pts = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
        return np.array([(part.pos[0] + c * a - s * b, part.pos[1] + s * a + c * b) for a, b in pts])
    return (part.pos[0], part.pos[1], part.size[0])


def draw_parts(grid: np.ndarray, frame: GridFrame, parts, slab=SLAB_M, value: int = 1) -> None:
    """Mark every cell touched by a part overlapping the height slab (in place)."""
    pad = frame.cell * 0.5
    scale = (1 << _SHIFT) / frame.cell
    for part in parts:
        lo, hi = part.z_range
        if hi <= slab[0] or lo >= slab[1]:
            continue
        out = part_outline(part)
        if isinstance(out, tuple):
            x, y, r = out
            cx, cy = (x - frame.x0) * scale - (1 << _SHIFT) / 2, (y - frame.y0) * scale - (1 << _SHIFT) / 2
            cv2.circle(grid, (int(round(cx)), int(round(cy))), int(math.ceil((r + pad) * scale)), value, -1,
                       lineType=cv2.LINE_8, shift=_SHIFT)
        else:
            # grow the rectangle by half a cell so every touched cell's centre is covered
            grown = out + _grow(out, pad)
            pix = np.round((grown - [frame.x0, frame.y0]) * scale - (1 << _SHIFT) / 2).astype(np.int32)
            cv2.fillPoly(grid, [pix], value, lineType=cv2.LINE_8, shift=_SHIFT)


def _grow(corners: np.ndarray, pad: float) -> np.ndarray:
    """Offsets that push each corner of a rectangle outward by `pad` along both of its edges."""
    pts = corners.tolist()
    n = len(pts)
    out = []
    for k in range(n):
        (x, y), (px, py), (nx, ny) = pts[k], pts[k - 1], pts[(k + 1) % n]
        ax, ay, bx, by = x - px, y - py, x - nx, y - ny
        la, lb = math.sqrt(ax * ax + ay * ay), math.sqrt(bx * bx + by * by)  # as np.linalg.norm sums them
        out.append((pad * (ax / la + bx / lb), pad * (ay / la + by / lb)))
    return np.array(out)


def occupancy(spec: SceneSpec, cell: float = CELL_M, slab=SLAB_M) -> tuple[np.ndarray, GridFrame]:
    """uint8 grid, 1 where a wall or object occupies the robot's height slab."""
    frame = GridFrame.around(spec.bounds, cell)
    grid = np.zeros(frame.shape, np.uint8)
    draw_parts(grid, frame, spec.structure, slab)
    draw_parts(grid, frame, [p for o in spec.objects for p in o.parts], slab)
    # outside every room is solid: the robot never leaves the apartment
    inside = np.zeros(frame.shape, np.uint8)
    for room in spec.rooms:
        pix = np.round((np.array(room.polygon) - [frame.x0, frame.y0]) / cell - 0.5).astype(np.int32)
        cv2.fillPoly(inside, [pix], 1)
    grid[inside == 0] = 1
    return grid, frame


def occluders(spec: SceneSpec, frame: GridFrame, min_top_m: float = 1.3, walls_only: bool = False) -> np.ndarray:
    """uint8 grid of what blocks a camera's view: walls, and (unless `walls_only`) furniture
    reaching above `min_top_m`. Lower furniture is seen over from the camera's height."""
    grid = np.zeros(frame.shape, np.uint8)
    draw_parts(grid, frame, [p for p in spec.structure if p.material == "paint"], slab=(0.5, min_top_m))
    if not walls_only:
        tall = [p for o in spec.objects if o.height > min_top_m and o.category != "door" for p in o.parts]
        draw_parts(grid, frame, tall, slab=(min_top_m - 0.01, min_top_m))
    return grid


def clearance(occ: np.ndarray, cell: float) -> np.ndarray:
    """Distance in metres from each cell centre to the nearest occupied cell centre."""
    return cv2.distanceTransform((occ == 0).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE) * cell


def inflate(clear_m: np.ndarray, radius: float, cell: float) -> np.ndarray:
    """bool grid: True where a robot of `radius` may stand."""
    return clear_m > radius + 0.5 * cell


def components(free: np.ndarray) -> np.ndarray:
    """int32 labels of 8-connected free regions (0 is blocked)."""
    _, labels = cv2.connectedComponents(free.astype(np.uint8), connectivity=8)
    return labels


def room_raster(spec: SceneSpec, frame: GridFrame) -> np.ndarray:
    """int16 grid: index of the room containing each cell centre, -1 outside every room."""
    grid = np.full(frame.shape, -1, np.int16)
    for k, room in enumerate(spec.rooms):
        pix = np.round((np.array(room.polygon) - [frame.x0, frame.y0]) / frame.cell - 0.5).astype(np.int32)
        cv2.fillPoly(grid, [pix], k)
    return grid


@dataclass
class SceneGrid:
    """What every robot radius shares in one scene: occupancy, clearance, room raster.

    Build once per scene; `navmap(radius)` is then cheap (a threshold).
    """

    spec: SceneSpec
    frame: GridFrame
    occ: np.ndarray
    clear_m: np.ndarray
    rooms: np.ndarray
    view_blockers: np.ndarray  # walls and tall furniture (see `occluders`)
    wall_blockers: np.ndarray  # walls alone

    @classmethod
    def build(cls, spec: SceneSpec, cell: float = CELL_M) -> "SceneGrid":
        occ, frame = occupancy(spec, cell)
        return cls(spec, frame, occ, clearance(occ, cell), room_raster(spec, frame), occluders(spec, frame),
                   occluders(spec, frame, walls_only=True))

    def navmap(self, radius: float) -> "NavMap":
        nm = NavMap(self.spec, float(radius), self.frame, self.occ, self.clear_m,
                    inflate(self.clear_m, radius, self.frame.cell), self.rooms)
        nm.view_blockers, nm.wall_blockers = self.view_blockers, self.wall_blockers
        return nm


@dataclass
class NavMap:
    """The navigable area of one scene for one robot radius, with cached geodesic fields.

    Build with `NavMap.build(spec, radius)`. `free` is the inflated free space, `reachable`
    the part of it connected to `start` once `restrict_to(start)` is called.
    """

    spec: SceneSpec
    radius: float
    frame: GridFrame
    occ: np.ndarray
    clear_m: np.ndarray
    free: np.ndarray
    rooms: np.ndarray
    _fields: dict = field(default_factory=dict, repr=False)
    view_blockers: np.ndarray | None = field(default=None, repr=False)
    wall_blockers: np.ndarray | None = field(default=None, repr=False)

    @classmethod
    def build(cls, spec: SceneSpec, radius: float, cell: float = CELL_M) -> "NavMap":
        return SceneGrid.build(spec, cell).navmap(radius)

    def _centres(self) -> tuple[np.ndarray, np.ndarray]:
        if "centres" not in self._fields:
            jj = np.arange(self.frame.shape[1])
            ii = np.arange(self.frame.shape[0])
            self._fields["centres"] = (self.frame.x0 + (jj[None, :] + 0.5) * self.frame.cell,
                                       self.frame.y0 + (ii[:, None] + 0.5) * self.frame.cell)
        return self._fields["centres"]

    # -- queries ---------------------------------------------------------------------------
    def is_free(self, x: float, y: float) -> bool:
        i, j = self.frame.to_cell(x, y)
        return self.frame.inside(i, j) and bool(self.free[i, j])

    def free_points(self, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """Vectorized is_free: bool array shaped like xs (off the grid is not free)."""
        if "free_pad" not in self._fields:  # a blocked border: off-grid points land on it
            self._fields["free_pad"] = np.pad(self.free, 1)
        fr = self.frame
        i = cell_index(ys, fr.y0, fr.cell, -1, fr.shape[0]) + 1
        j = cell_index(xs, fr.x0, fr.cell, -1, fr.shape[1]) + 1
        return self._fields["free_pad"][i, j]

    def clear_around(self, x: float, y: float, reach_m: float) -> bool:
        """True if every point within `reach_m` of (x, y) is free: one look-up in the distance
        transform of the free space, so a move in the open skips its per-point checks.

        A point within reach lies in a cell whose centre is within reach + cell x sqrt(2) of
        the centre of (x, y)'s cell; every such cell is free when the nearest blocked cell
        centre is farther than that (and the grid edge too)."""
        if "free_dt" not in self._fields:
            self._fields["free_dt"] = cv2.distanceTransform(self.free.astype(np.uint8), cv2.DIST_L2,
                                                            cv2.DIST_MASK_PRECISE)
        fr = self.frame
        i, j = fr.to_cell(x, y)
        span = reach_m / fr.cell + math.sqrt(2.0)
        edge = int(span) + 2
        if not (edge <= i < fr.shape[0] - edge and edge <= j < fr.shape[1] - edge):
            return False
        return float(self._fields["free_dt"][i, j]) > span

    def clearance_points(self, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        fr = self.frame
        i = cell_index(ys, fr.y0, fr.cell, 0, fr.shape[0] - 1)
        j = cell_index(xs, fr.x0, fr.cell, 0, fr.shape[1] - 1)
        return self.clear_m[i, j]

    def room_at(self, x: float, y: float) -> str | None:
        i, j = self.frame.to_cell(x, y)
        if not self.frame.inside(i, j) or self.rooms[i, j] < 0:
            return None
        return self.spec.rooms[int(self.rooms[i, j])].id

    def coarse(self, factor: int = 2) -> "NavMap":
        """This map at `factor` times the cell size, for cheap approximate geodesics (about
        factor**2 times fewer cells to march), cached. A coarse cell is free when any of its
        cells is, so no doorway closes; free space is never bridged across a wall, since
        inflation keeps free cells on either side of one the wall plus 2 x radius apart."""
        key = ("coarse", factor)
        if key not in self._fields:
            rows, cols = (-(-n // factor) * factor for n in self.frame.shape)

            def pool(a, fill, how):
                p = np.full((rows, cols), fill, a.dtype)
                p[:a.shape[0], :a.shape[1]] = a
                return how(p.reshape(rows // factor, factor, cols // factor, factor), axis=(1, 3))

            fr = self.frame
            frame = GridFrame(fr.x0, fr.y0, fr.cell * factor, (rows // factor, cols // factor))
            self._fields[key] = NavMap(self.spec, self.radius, frame, pool(self.occ, 1, np.min),
                                       pool(self.clear_m, 0.0, np.max), pool(self.free, False, np.any),
                                       self.rooms[::factor, ::factor].copy())
        return self._fields[key]

    @property
    def labels(self) -> np.ndarray:
        """Connected-component labels of the free space (cached)."""
        if "labels" not in self._fields:
            self._fields["labels"] = components(self.free)
        return self._fields["labels"]

    # -- geodesics -------------------------------------------------------------------------
    def geodesic_field(self, goal_mask: np.ndarray, key, margin_m: float = 0.0) -> np.ndarray:
        """Geodesic distance (m) from every free cell to the goal region; inf where unreachable.

        Cached under `key`, which the caller chooses to identify the goal (a point, an object).
        With a margin, travel is slower (down to a quarter speed) where the clearance beyond
        the radius is under margin_m: a cost field whose descent keeps off walls and corners.
        """
        if key in self._fields:
            return self._fields[key]
        goal = goal_mask & self.free
        if not goal.any():
            raise ValueError(f"goal region {key!r} has no free cell for radius {self.radius}")
        if "blocked" not in self._fields:
            self._fields["blocked"] = ~self.free
        blocked = self._fields["blocked"]
        phi = np.ma.MaskedArray(np.where(goal, -1.0, 1.0), mask=blocked)
        if margin_m > 0.0:
            speed = np.clip((self.clear_m - self.radius) / margin_m, 0.25, 1.0)
            dist = skfmm.travel_time(phi, speed, dx=self.frame.cell)
        else:
            dist = skfmm.distance(phi, dx=self.frame.cell)
        out = np.ma.filled(dist, np.inf)
        np.maximum(out, 0.0, out=out)  # inside the goal region fmm counts negative
        out[goal] = 0.0
        out[blocked] = np.inf
        labels = self.labels
        if labels.max() > 1:  # cells cut off from the goal are left as positive distances by fmm
            goal_labels = np.unique(labels[goal])
            keep = labels == goal_labels[0] if len(goal_labels) == 1 else np.isin(labels, goal_labels)
            out[~keep] = np.inf
        self._fields[key] = out
        return out

    def point_goal(self, x: float, y: float, radius_m: float = 0.0) -> np.ndarray:
        """Mask of cells within `radius_m` of a point (at least the point's own cell)."""
        cx, cy = self._centres()
        mask = (cx - x) ** 2 + (cy - y) ** 2 <= max(radius_m, 0.0) ** 2
        i, j = self.frame.to_cell(x, y)
        if self.frame.inside(i, j):
            mask[i, j] = True
        return mask

    def object_goal(self, obj: SceneObject, radius_m: float) -> np.ndarray:
        """Mask of cells within `radius_m` of an object's footprint."""
        mask = np.zeros(self.frame.shape, bool)
        mask[self.object_cells(obj, radius_m)] = True
        return mask

    def object_cells(self, obj: SceneObject, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
        """(rows, cols), in row-major order, of the cells within `radius_m` of an object's
        footprint (computed in a window around it)."""
        reach = math.hypot(*obj.half_extents) + radius_m + self.frame.cell
        i0, j0 = self.frame.to_cell(obj.pos[0] - reach, obj.pos[1] - reach)
        i1, j1 = self.frame.to_cell(obj.pos[0] + reach, obj.pos[1] + reach)
        i0, j0 = max(i0, 0), max(j0, 0)
        i1, j1 = min(i1 + 1, self.frame.shape[0]), min(j1 + 1, self.frame.shape[1])
        if i0 >= i1 or j0 >= j1:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        cx, cy = self._centres()
        cx, cy = cx[:, j0:j1], cy[i0:i1, :]
        c, s = math.cos(obj.yaw), math.sin(obj.yaw)
        dx, dy = cx - obj.pos[0], cy - obj.pos[1]
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        ex = np.maximum(np.abs(lx) - obj.half_extents[0], 0.0)
        ey = np.maximum(np.abs(ly) - obj.half_extents[1], 0.0)
        ii, jj = np.nonzero(np.hypot(ex, ey) <= radius_m)
        return ii + i0, jj + j0

    def distances(self, field_m: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """Bilinear geodesic distance at many points; a point whose 2x2 neighbourhood holds
        a blocked cell (or leaves the grid) takes its own cell's value."""
        fr = self.frame
        rows, cols = fr.shape
        xs, ys = np.asarray(xs, np.float64), np.asarray(ys, np.float64)
        fx, fy = (xs - fr.x0) / fr.cell - 0.5, (ys - fr.y0) / fr.cell - 0.5
        j0f, i0f = np.floor(fx), np.floor(fy)
        i0 = np.minimum(np.maximum(i0f.astype(np.int64), 0), rows - 2)
        j0 = np.minimum(np.maximum(j0f.astype(np.int64), 0), cols - 2)
        flat, k = field_m.ravel(), i0 * cols + j0
        b00, b01, b10, b11 = flat[k], flat[k + 1], flat[k + cols], flat[k + cols + 1]
        tx, ty = fx - j0f, fy - i0f
        with np.errstate(invalid="ignore"):  # inf * 0: that neighbourhood holds a blocked cell
            value = (b00 * (1 - tx) + b01 * tx) * (1 - ty) + (b10 * (1 - tx) + b11 * tx) * ty
        ok = np.isfinite(value) & (i0f == i0) & (j0f == j0)  # finite: all four cells are
        if ok.all():
            return value
        i = np.floor((ys - fr.y0) / fr.cell).astype(np.int64)
        j = np.floor((xs - fr.x0) / fr.cell).astype(np.int64)
        inside = (i >= 0) & (i < rows) & (j >= 0) & (j < cols)
        here = np.full(xs.shape, np.inf)
        here[inside] = field_m[i[inside], j[inside]]
        return np.where(ok, value, here)

    def distance(self, field_m: np.ndarray, x: float, y: float) -> float:
        """`distances` at one point, in plain floats (the same operations in the same order)."""
        fr = self.frame
        i, j = math.floor((y - fr.y0) / fr.cell), math.floor((x - fr.x0) / fr.cell)
        if not (0 <= i < fr.shape[0] and 0 <= j < fr.shape[1]):
            return math.inf
        fx, fy = (x - fr.x0) / fr.cell - 0.5, (y - fr.y0) / fr.cell - 0.5
        j0, i0 = math.floor(fx), math.floor(fy)
        if not (0 <= i0 < fr.shape[0] - 1 and 0 <= j0 < fr.shape[1] - 1):
            return float(field_m[i, j])
        b00, b01 = float(field_m[i0, j0]), float(field_m[i0, j0 + 1])
        b10, b11 = float(field_m[i0 + 1, j0]), float(field_m[i0 + 1, j0 + 1])
        if not (math.isfinite(b00) and math.isfinite(b01) and math.isfinite(b10) and math.isfinite(b11)):
            return float(field_m[i, j])
        tx, ty = fx - j0, fy - i0
        return (b00 * (1 - tx) + b01 * tx) * (1 - ty) + (b10 * (1 - tx) + b11 * tx) * ty

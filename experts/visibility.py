"""What a camera at a pose can see, by ray casting on the navmap's occluder grids.

Experts never touch the renderer: the explorer grows its map of seen cells from these
rays, and tasks test whether an object is in view from its footprint. Walls are full
height; furniture taller than the camera blocks the view, lower furniture is seen over.
"""

from __future__ import annotations

import math

import numpy as np

from datagen.world.navmap import NavMap, cell_index

RANGE_M = 5.0
RAY_STEP_DEG = 2.0


def _samples(navmap: NavMap, blockers: np.ndarray, x: float, y: float, angles: np.ndarray, range_m: float):
    """Cells along each ray up to its first blocker: (rows, cols) of the seen cells."""
    fr = navmap.frame
    d = np.arange(0.0, range_m, fr.cell * 0.5)
    px = x + np.cos(angles)[:, None] * d
    py = y + np.sin(angles)[:, None] * d
    i = cell_index(py, fr.y0, fr.cell, 0, fr.shape[0] - 1)
    j = cell_index(px, fr.x0, fr.cell, 0, fr.shape[1] - 1)
    hit = blockers[i, j] > 0
    first = np.where(hit.any(axis=1), hit.argmax(axis=1), d.size)
    keep = np.arange(d.size)[None, :] <= first[:, None]  # the blocking cell itself is seen
    return i[keep], j[keep]


def seen_cells(navmap: NavMap, pose, hfov_deg: float = 90.0, range_m: float = RANGE_M) -> tuple[np.ndarray, np.ndarray]:
    half = math.radians(hfov_deg) / 2
    angles = pose[2] + np.radians(np.arange(-math.degrees(half), math.degrees(half) + 1e-9, RAY_STEP_DEG))
    return _samples(navmap, navmap.view_blockers, pose[0], pose[1], angles, range_m)


def footprint_points(obj, per_edge: int = 6) -> np.ndarray:
    corners = np.array(obj.footprint())
    pts = [corners[k] + (corners[(k + 1) % 4] - corners[k]) * t for k in range(4) for t in np.linspace(0, 1, per_edge,
                                                                                                   endpoint=False)]
    return np.vstack([pts, [obj.pos]])


def object_visible(navmap: NavMap, pose, obj, hfov_deg: float = 90.0, range_m: float = RANGE_M,
                   walls_only: bool = False) -> bool:
    """Is any point of the object's footprint inside the horizontal field of view, within
    range, with a clear line from the camera (the object's own cells do not block)?"""
    blockers = navmap.wall_blockers if walls_only else navmap.view_blockers
    pts = footprint_points(obj)
    dx, dy = pts[:, 0] - pose[0], pts[:, 1] - pose[1]
    dist = np.hypot(dx, dy)
    rel = np.abs(np.remainder(np.arctan2(dy, dx) - pose[2] + math.pi, 2 * math.pi) - math.pi)
    cand = (dist <= range_m) & (rel <= math.radians(hfov_deg) / 2)
    if not cand.any():
        return False
    own = navmap.object_goal(obj, navmap.frame.cell)
    fr = navmap.frame
    for (px, py), d in zip(pts[cand], dist[cand]):
        n = max(int(d / (fr.cell * 0.5)), 1)
        t = np.linspace(0.0, 1.0, n + 1)
        i = np.clip(np.floor((pose[1] + t * (py - pose[1]) - fr.y0) / fr.cell).astype(np.int64), 0, fr.shape[0] - 1)
        j = np.clip(np.floor((pose[0] + t * (px - pose[0]) - fr.x0) / fr.cell).astype(np.int64), 0, fr.shape[1] - 1)
        if not ((blockers[i, j] > 0) & ~own[i, j]).any():
            return True
    return False

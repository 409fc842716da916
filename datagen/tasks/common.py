"""Helpers every task samples episodes with: the reachable part of a scene, start poses,
viewpoints of objects, and the episode's path metrics."""

from __future__ import annotations

import math

import numpy as np

from datagen.errors import EpisodeSamplingError
from datagen.world.actions import TURN_RAD, Pose
from datagen.world.navmap import NavMap

VIEW_M = 1.0  # a viewpoint is within this of the object's footprint


def main_component(navmap: NavMap) -> np.ndarray:
    labels = navmap.labels
    counts = np.bincount(labels[labels > 0])
    return labels == (int(np.argmax(counts)) if counts.size else -1)


def view_cells(navmap: NavMap, obj) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cells near an object's footprint (row-major) and their squared distance to a point
    0.6 m before its front. They depend on the scene alone: a task computes them once."""
    ii, jj = navmap.object_cells(obj, VIEW_M)
    fx = obj.pos[0] - math.sin(obj.yaw) * (obj.half_extents[1] + 0.6)
    fy = obj.pos[1] + math.cos(obj.yaw) * (obj.half_extents[1] + 0.6)
    cx, cy = navmap.frame.x0 + (jj + 0.5) * navmap.frame.cell, navmap.frame.y0 + (ii + 0.5) * navmap.frame.cell
    return ii, jj, (cx - fx) ** 2 + (cy - fy) ** 2


def viewpoint(navmap: NavMap, obj, reachable: np.ndarray, cells=None) -> tuple[float, float] | None:
    """The reachable cell near the object's footprint closest to a point 0.6 m before its front
    (the first in row-major order on a tie); `cells`: its `view_cells`, if already known."""
    ii, jj, d2 = view_cells(navmap, obj) if cells is None else cells
    ok = reachable[ii, jj]
    if not ok.any():
        return None
    k = int(np.argmin(np.where(ok, d2, np.inf)))
    fr = navmap.frame
    return float(fr.x0 + (jj[k] + 0.5) * fr.cell), float(fr.y0 + (ii[k] + 0.5) * fr.cell)


def random_start(navmap: NavMap, reachable: np.ndarray, rng: np.random.Generator) -> Pose:
    """A free cell of the main component, heading on the 30-degree lattice (axis-aligned doors
    then lie on the lattice too)."""
    ii, jj = np.nonzero(reachable & (navmap.clear_m > navmap.radius + 0.15))
    if len(ii) == 0:
        raise EpisodeSamplingError("no free start cell")
    k = int(rng.integers(len(ii)))
    x, y = navmap.frame.to_world(int(ii[k]), int(jj[k]))
    return Pose(x, y, float(int(rng.integers(12)) * TURN_RAD - math.pi))



def path_length(poses) -> float:
    return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(poses, poses[1:]))


def spl(success: bool, shortest: float, path: float) -> float:
    return float(success) * shortest / max(path, shortest, 1e-9)

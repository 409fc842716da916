"""Humans' walking paths: RRTConnect between waypoints on the navmap (the straight line
first), simplified and B-spline smoothed, then walked at a steady pace facing the way it goes.
Planned before anything renders, so a walk never depends on the robot."""

from __future__ import annotations

import math

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou


def _segment_free(navmap, a, b, free) -> bool:
    n = max(int(math.hypot(b[0] - a[0], b[1] - a[1]) / 0.01), 1)  # 1 cm: no corner of a cell is skipped
    t = np.linspace(0, 1, n + 1)
    return bool(free(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])).all())


def plan_path(navmap, start, goal, seed: int, time_limit_s: float = 0.5) -> list[tuple[float, float]] | None:
    """A smooth collision-free path from start to goal on `navmap` (its robot radius is the
    walker's), or None. The straight line first; then OMPL RRTConnect, simplify, B-spline."""
    free = navmap.free_points
    if _segment_free(navmap, start, goal, free):
        return [tuple(start), tuple(goal)]
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(int(seed) % (2**31 - 1) + 1)
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    fr = navmap.frame
    bounds.setLow(0, fr.x0)
    bounds.setHigh(0, fr.x0 + fr.shape[1] * fr.cell)
    bounds.setLow(1, fr.y0)
    bounds.setHigh(1, fr.y0 + fr.shape[0] * fr.cell)
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    si = ss.getSpaceInformation()

    rows, cols = fr.shape
    cells = navmap.free.ravel().tolist()  # OMPL asks millions of times: plain list lookups, no numpy
    x0, y0, cell = fr.x0, fr.y0, fr.cell

    class Valid(ob.StateValidityChecker):
        def isValid(self, s):  # noqa: N802 (OMPL's name); the arithmetic of NavMap.is_free
            i, j = math.floor((s[1] - y0) / cell), math.floor((s[0] - x0) / cell)
            return 0 <= i < rows and 0 <= j < cols and cells[i * cols + j]

    checker = Valid(si)
    ss.setStateValidityChecker(checker)
    extent = math.hypot(fr.shape[0], fr.shape[1]) * fr.cell
    si.setStateValidityCheckingResolution(0.5 * fr.cell / extent)  # a fraction of the space's extent
    s, g = space.allocState(), space.allocState()
    s[0], s[1], g[0], g[1] = float(start[0]), float(start[1]), float(goal[0]), float(goal[1])
    ss.setStartAndGoalStates(s, g)
    ss.setPlanner(og.RRTConnect(si))
    if not ss.solve(time_limit_s) or not ss.haveExactSolutionPath():
        return None
    ss.simplifySolution()
    path = ss.getSolutionPath()
    polyline = og.PathGeometric(path)
    og.PathSimplifier(si).smoothBSpline(path, 3)
    # smoothing can cut a corner through a wall: then the simplified polyline is walked.
    # Either is checked as OMPL checks motions, every half cell (a 1 cm check threw away
    # 70% of the paths for grazing a corner of a cell of the inflated map, which leaves the
    # walker its radius from any solid all the same)
    for p in (path, polyline):
        if p.check():
            return [(round(p.getState(k)[0], 4), round(p.getState(k)[1], 4)) for k in range(p.getStateCount())]
    return None


def resample(points, speed_m: float) -> np.ndarray:
    """Positions along a polyline every `speed_m` metres, with the heading of travel: (N, 3)."""
    pts = np.asarray(points, float)
    seg = np.hypot(*(pts[1:] - pts[:-1]).T)
    total = float(seg.sum())
    n = max(int(math.floor(total / speed_m)), 1)
    s = np.minimum(np.arange(n + 1) * speed_m, total)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    x = np.interp(s, cum, pts[:, 0])
    y = np.interp(s, cum, pts[:, 1])
    if s[-1] < total:
        x, y = np.append(x, pts[-1, 0]), np.append(y, pts[-1, 1])
    dx, dy = np.gradient(x), np.gradient(y)
    yaw = np.arctan2(dy, dx)
    return np.stack([x, y, yaw], axis=1)

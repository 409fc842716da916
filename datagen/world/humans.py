"""Eight described avatars built from primitives, and walking paths planned with OMPL.

Each avatar is a distinct combination its description states (sex presentation, top and
its colour, trousers / skirt / dress colour, hat or bag), so "the man in a blue t-shirt
and black pants" is true of the render and singles him out. An avatar is three mocap
bodies (body, left leg, right leg) so legs can swing as it walks. Paths: RRTConnect
between random waypoints on the navmap (the straight line first), simplified, smoothed,
then walked at a steady speed of at most 0.15 m per agent step, facing the way it goes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from datagen.world.spec import Part


def article(word: str) -> str:
    return "an" if word[:1] in "aeiou" else "a"

HUMAN_RADIUS_M = 0.25
MAX_SPEED_M = 0.15  # per agent step


@dataclass(frozen=True)
class Avatar:
    key: str
    sex: str  # "man" | "woman"
    top: str  # "t-shirt" | "shirt" | "dress" | "top"
    top_color: str
    bottom: str  # "pants" | "skirt" | "" (a dress covers both)
    bottom_color: str
    extra: str = ""  # "hat" | "bag" | ""
    extra_color: str = ""
    hair_color: str = "black"

    @property
    def description(self) -> str:
        s = f"{self.sex} in {article(self.top_color)} {self.top_color} {self.top}"
        if self.bottom:
            s += f" and {self.bottom_color} {self.bottom}"
        if self.extra:
            s += f" with {article(self.extra_color)} {self.extra_color} {self.extra}"
        return s

    def colors(self) -> dict[str, str]:
        """Part name -> colour name, for tests that look for the colours in the pixels."""
        out = {"top": self.top_color, "bottom": self.bottom_color or self.top_color}
        if self.extra:
            out[self.extra] = self.extra_color
        return out


AVATARS = (
    Avatar("a0", "man", "t-shirt", "blue", "pants", "black"),
    Avatar("a1", "woman", "dress", "yellow", "", "yellow", hair_color="brown"),
    Avatar("a2", "man", "shirt", "red", "pants", "gray", "hat", "black"),
    Avatar("a3", "woman", "shirt", "green", "pants", "blue", "bag", "brown", hair_color="brown"),
    Avatar("a4", "man", "shirt", "white", "pants", "brown", hair_color="brown"),
    Avatar("a5", "woman", "top", "purple", "skirt", "black", hair_color="black"),
    Avatar("a6", "man", "t-shirt", "orange", "pants", "blue", "hat", "red"),
    Avatar("a7", "woman", "shirt", "pink", "pants", "white", hair_color="beige"),
)

# skin and hair are scenery colours, not referred to
SKIN = "beige"


def avatar_parts(a: Avatar) -> dict[str, tuple[Part, ...]]:
    """Geoms per mocap body ('body', 'leg_l', 'leg_r'), in the body's frame (facing +x,
    origin on the floor under the body; legs hang from the hip at 0.85 m)."""
    hip = 0.85
    torso_top = 1.45
    body = [
        Part("box", (0.0, 0.0, (hip + torso_top) / 2), (0.11, 0.19, (torso_top - hip) / 2), 0.0, a.top_color, "fabric"),
        Part("sphere", (0.0, 0.0, 1.6), (0.11,), 0.0, SKIN, "plastic"),
        Part("sphere", (-0.02, 0.0, 1.65), (0.105,), 0.0, a.hair_color, "fabric"),
        Part("box", (0.0, 0.25, 1.12), (0.05, 0.05, 0.28), 0.0, a.top_color if a.top in ("shirt", "top") else SKIN, "fabric"),
        Part("box", (0.0, -0.25, 1.12), (0.05, 0.05, 0.28), 0.0, a.top_color if a.top in ("shirt", "top") else SKIN, "fabric"),
    ]
    if a.top == "dress":
        body.append(Part("cylinder", (0.0, 0.0, 0.62), (0.2, 0.24), 0.0, a.top_color, "fabric"))
    if a.bottom == "skirt":
        body.append(Part("cylinder", (0.0, 0.0, 0.7), (0.19, 0.16), 0.0, a.bottom_color, "fabric"))
    if a.extra == "hat":
        body.append(Part("cylinder", (0.0, 0.0, 1.76), (0.12, 0.05), 0.0, a.extra_color, "fabric"))
    if a.extra == "bag":
        body.append(Part("box", (-0.17, 0.0, 1.1), (0.06, 0.14, 0.18), 0.0, a.extra_color, "leather"))
    leg_color = a.bottom_color if a.bottom == "pants" else SKIN
    leg = lambda: (Part("box", (0.0, 0.0, -hip / 2), (0.07, 0.07, hip / 2), 0.0, leg_color, "fabric"),)  # noqa: E731
    return {"body": tuple(body), "leg_l": leg(), "leg_r": leg()}


def leg_offsets(side: int) -> tuple[float, float]:
    """(lateral offset m, hip height m) of a leg's mocap body: left is +y."""
    return (0.1 * side, 0.85)


# -- walking paths --------------------------------------------------------------------------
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
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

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

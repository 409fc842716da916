"""The human-tracking local planner for the following task.

It knows where every human is and will be over the next few steps (their planned walks),
and searches every sequence of FORWARD / LEFT / RIGHT over that horizon with the world's
own action model. A sequence earns a point for each step that ends with the target in
view (inside the field of view, clear line of sight) and 1-2.5 m away, loses for every
step in reach of a human, and is charged at its end the steps still needed to get within
1.5 m of the target along a geodesic field in which the other humans are obstacles (so a
person standing in a doorway is walked around, not pushed against). The first action of
the best sequence is taken: a FORWARD that would end within reach of any human is never
taken, so the robot never moves into a human; inside the band FORWARD costs more than a
turn, so it turns to keep the target in view rather than stepping closer. It STOPs only
once the target has reached its last waypoint, while facing it within 2 m.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from datagen.world.actions import FORWARD_M, TURN_RAD, Action, Pose, forward_many
from datagen.world.humans import HUMAN_RADIUS_M
from datagen.world.navmap import NavMap, cell_index
from experts.geodesic import PRIMITIVES

BAND_M = (1.0, 2.5)  # the following band: the target this far away and in view
NEAR_M = 1.5  # the end cost counts steps until the target is this near, geodesically
STOP_M = 2.0
FACING_RAD = math.radians(20)
VIEW_MARGIN_RAD = math.radians(10)  # the search counts the target in view 5 degrees inside each edge
HORIZON = 4  # steps searched ahead: 3**4 sequences
REFRESH_STEPS = 3  # the geodesic field to the target is remade this often
FORWARD_COST = 0.05  # per FORWARD, against 0.02 a turn: at equal reward, stay back and turn
TURN_COST = 0.02
CONTACT_COST = 100.0
HIT_COST = 0.3  # a FORWARD that runs into furniture or a wall
CLEAR_M, CLEAR_COST = 0.1, 0.3  # closer than this to an obstacle costs up to this  # a step in reach of a human (that the human walks into)
MARGIN_M = 0.15  # the field runs slower this near walls, so its descent keeps off corners
_MOVES = (Action.FORWARD, Action.TURN_LEFT, Action.TURN_RIGHT)


def sees(navmap: NavMap, xs, ys, yaws, point, hfov_rad: float) -> np.ndarray:
    """Is `point` (a human) in view from each pose: inside the horizontal field of view, with
    a clear line of sight (walls and tall furniture block it; the last 0.3 m, the human's
    own body and the cells beside it, do not). The task's following rate uses this too."""
    xs, ys, yaws = np.atleast_1d(xs), np.atleast_1d(ys), np.atleast_1d(yaws)
    dx, dy = point[0] - xs, point[1] - ys
    d = np.hypot(dx, dy)
    rel = np.abs(np.remainder(np.arctan2(dy, dx) - yaws + math.pi, 2 * math.pi) - math.pi)
    fr = navmap.frame
    n = max(int(float(d.max(initial=0.0)) / (fr.cell * 0.5)), 1) + 1
    t = np.linspace(0.0, 1.0, n)[None, :] * (np.maximum(d - 0.3, 0.0) / np.maximum(d, 1e-9))[:, None]
    i = cell_index(ys[:, None] + t * dy[:, None], fr.y0, fr.cell, 0, fr.shape[0] - 1)
    j = cell_index(xs[:, None] + t * dx[:, None], fr.x0, fr.cell, 0, fr.shape[1] - 1)
    clear = ~(navmap.view_blockers[i, j] > 0).any(axis=1)
    return (rel <= hfov_rad / 2) & clear


class HumanFollower:
    def __init__(self, navmap: NavMap, hfov_rad: float):
        self.navmap, self.hfov = navmap, hfov_rad
        self._field, self._age = None, REFRESH_STEPS
        self._reach = navmap.radius + HUMAN_RADIUS_M + 0.05

    def act(self, pose: Pose, future: np.ndarray, target_done: bool) -> Action:
        """future: (HORIZON + 1, N, 2+) every human's position from now on, the target first."""
        tx, ty = float(future[0, 0, 0]), float(future[0, 0, 1])
        dist = math.hypot(tx - pose[0], ty - pose[1])
        rel = math.remainder(math.atan2(ty - pose[1], tx - pose[0]) - pose[2], 2 * math.pi)
        if target_done and dist <= STOP_M and sees(self.navmap, pose[0], pose[1], pose[2], (tx, ty), self.hfov)[0]:
            if abs(rel) <= FACING_RAD:
                return Action.STOP
            return Action.TURN_LEFT if rel > 0 else Action.TURN_RIGHT
        if self._field is None or self._age >= REFRESH_STEPS:
            self._field = self._field_to(pose, future[0])
            self._age = 0
        self._age += 1
        # once the target stands still, keeping it in view no longer pays: just get near it
        return _MOVES[int(np.argmax(self._search(pose, future, 0.0 if target_done else 1.0)))]

    def _search(self, pose: Pose, future: np.ndarray, view_reward: float) -> np.ndarray:
        """The best score reachable after each first move (order: _MOVES)."""
        nm = self.navmap
        xs, ys, yaws = np.array([pose[0]]), np.array([pose[1]]), np.array([pose[2]])
        score = np.zeros(1)
        for k in range(1, HORIZON + 1):
            fx, fy, hit = forward_many(xs, ys, yaws, nm)
            spare = np.maximum(0.0, CLEAR_M - (nm.clearance_points(fx, fy) - nm.radius)) / CLEAR_M
            penalty = HIT_COST * hit + CLEAR_COST * spare
            xs = np.stack([fx, xs, xs], axis=1).ravel()
            ys = np.stack([fy, ys, ys], axis=1).ravel()
            yaws = np.stack([yaws, yaws + TURN_RAD, yaws - TURN_RAD], axis=1).ravel()
            score = np.repeat(score, 3) - np.stack([FORWARD_COST + penalty, np.full(len(penalty), TURN_COST),
                                                   np.full(len(penalty), TURN_COST)], axis=1).ravel()
            humans = future[min(k, len(future) - 1)]
            contact = (np.hypot(xs[:, None] - humans[None, :, 0], ys[:, None] - humans[None, :, 1]) < self._reach).any(axis=1)
            if k == 1:  # never move into a human
                score = np.where(contact & (np.arange(3) == 0), -np.inf, score)
            score = score - CONTACT_COST * contact
            target = humans[0, :2]
            d = np.hypot(target[0] - xs, target[1] - ys)
            far = nm.distances(self._field, xs, ys) > NEAR_M  # a step spent still catching up
            score = score - far + view_reward * ((d >= BAND_M[0]) & (d <= BAND_M[1]) & sees(nm, xs, ys, yaws, target, self.hfov - VIEW_MARGIN_RAD))
        score = score - self._steps_to_near(xs, ys, yaws)
        return score.reshape(3, -1).max(axis=1)

    def _steps_to_near(self, xs, ys, yaws) -> np.ndarray:
        """Steps each pose still needs to be within NEAR_M of the target: the best of the
        primitives "k turns, then FORWARD" on the field, counting its turns and moves."""
        nm = self.navmap
        ks = np.array(PRIMITIVES)
        h = (yaws[:, None] + ks[None, :] * TURN_RAD).ravel()
        fx, fy, _ = forward_many(np.repeat(xs, len(ks)), np.repeat(ys, len(ks)), h, nm)
        left = np.maximum(nm.distances(self._field, fx, fy) - NEAR_M, 0.0) / FORWARD_M
        here = np.maximum(nm.distances(self._field, xs, ys) - NEAR_M, 0.0) / FORWARD_M
        via = (left + np.tile(np.abs(ks) + 1, len(xs))).reshape(len(xs), len(ks)).min(axis=1)
        best = np.where(here <= 0.0, 0.0, np.minimum(via, 1e3))
        return np.where(np.isfinite(best), best, 1e3)

    def _field_to(self, pose: Pose, humans: np.ndarray) -> np.ndarray:
        """Geodesic distance to the target, the other humans blocking the cells in their
        reach (except right where the robot stands, which must stay connected)."""
        nm = self.navmap
        goal = (round(float(humans[0, 0]), 2), round(float(humans[0, 1]), 2))
        plain = lambda: nm.geodesic_field(nm.point_goal(*goal), ("follow", goal, MARGIN_M), MARGIN_M)  # noqa: E731
        if len(humans) < 2:
            return plain()
        cx, cy = nm._centres()
        blocked = np.zeros(nm.frame.shape, bool)
        for hx, hy in humans[1:, :2]:
            blocked |= (cx - hx) ** 2 + (cy - hy) ** 2 <= self._reach ** 2
        blocked &= (cx - pose[0]) ** 2 + (cy - pose[1]) ** 2 > 0.1 ** 2
        around = dataclasses.replace(nm, free=nm.free & ~blocked, _fields={})
        mask = around.point_goal(*goal)
        if not (mask & around.free).any():
            return plain()
        field = around.geodesic_field(mask, "goal", MARGIN_M)
        return field if np.isfinite(around.distance(field, pose[0], pose[1])) else plain()

"""The human-tracking local planner for the following task.

Each step it knows where every human is and where the target has walked. Unless the target
is near and in sight, its goal is the target itself (humans walk only where the robot fits,
so the target stands on free cells; else where it was 1.5 m of walking ago), reached by the
same primitive search as every other expert on a geodesic field refreshed every few steps; primitives that would
end within reach of any human (where they will be next step) are forbidden, so the robot
never moves into a human. Inside the band (<= 2 m) it turns to face the target rather than
stepping closer, and steps forward only to close in beyond 1.5 m. It STOPs only once the
target has reached its last waypoint, while facing it within 2 m.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from datagen.world.actions import Action, Pose, forward_many
from datagen.world.humans import HUMAN_RADIUS_M
from datagen.world.navmap import NavMap
from experts.geodesic import PRIMITIVES, GeodesicFollower

BAND_M = 2.0
CLOSE_M = 1.5
BEHIND_M = 1.5
FACING_RAD = math.radians(20)
REFRESH_STEPS = 3


class HumanFollower:
    def __init__(self, navmap: NavMap):
        self.navmap = navmap
        self.follower = GeodesicFollower(navmap)
        self._field, self._field_age = None, REFRESH_STEPS

    def _too_close(self, x: np.ndarray, y: np.ndarray, humans: np.ndarray) -> np.ndarray:
        if len(humans) == 0:
            return np.zeros(len(x), bool)
        reach = self.navmap.radius + HUMAN_RADIUS_M + 0.05
        d = np.hypot(x[:, None] - humans[None, :, 0], y[:, None] - humans[None, :, 1])
        return (d < reach).any(axis=1)

    def forward_is_safe(self, pose: Pose, humans_next: np.ndarray) -> bool:
        xs, ys, _ = forward_many(pose[0], pose[1], np.array([pose[2]]), self.navmap)
        return not self._too_close(xs, ys, humans_next)[0]

    def act(self, pose: Pose, target: np.ndarray, humans_next: np.ndarray, target_done: bool,
            trail: tuple[float, float] | None = None) -> Action:
        """target: (x, y, yaw) now; humans_next: (N, 2) every human's position next step;
        trail: where the target was about 1.5 m of walking ago."""
        self._pose_xy = (pose[0], pose[1])
        dx, dy = target[0] - pose[0], target[1] - pose[1]
        dist = math.hypot(dx, dy)
        rel = math.remainder(math.atan2(dy, dx) - pose[2], 2 * math.pi)
        turn = Action.TURN_LEFT if rel > 0 else Action.TURN_RIGHT
        if dist <= BAND_M and self._open_line(pose, target, dist):
            if abs(rel) > FACING_RAD:
                return turn
            if target_done:
                return Action.STOP
            moved = forward_many(pose[0], pose[1], np.array([pose[2]]), self.navmap)
            if dist > CLOSE_M and not moved[2][0] and self.forward_is_safe(pose, humans_next):
                return Action.FORWARD
            # wait, facing the target: the turn that keeps it nearest the centre of view
            left = abs(math.remainder(rel - math.radians(30), 2 * math.pi))
            right = abs(math.remainder(rel + math.radians(30), 2 * math.pi))
            return Action.TURN_LEFT if left <= right else Action.TURN_RIGHT
        if self.navmap.is_free(target[0], target[1]):  # the target itself, by the geodesic way round
            goal = (float(target[0]), float(target[1]))
        elif trail is not None and self.navmap.is_free(*trail):  # else where it walked
            goal = trail
        else:
            goal = self._goal(target)
        if self._field is None or self._field_age >= REFRESH_STEPS:
            self._field = self._field_around_humans(goal, target, humans_next)
            self._field_age = 0
        self._field_age += 1
        ends = self.follower.endpoints(pose)
        xs, ys, _ = ends
        scores = self.follower.scores(self._field, pose, ends)
        scores = np.where(self._too_close(xs, ys, humans_next), -np.inf, scores)
        if not np.isfinite(scores).any():
            return turn
        k = PRIMITIVES[int(np.argmax(scores))]
        if k == 0:
            return Action.FORWARD
        return Action.TURN_LEFT if k > 0 else Action.TURN_RIGHT

    def _field_around_humans(self, goal, target: np.ndarray, humans: np.ndarray) -> np.ndarray:
        """A geodesic field to the goal in which the other humans are obstacles, so a person
        standing in a doorway is walked around, not pushed against."""
        others = [h for h in humans if math.hypot(h[0] - target[0], h[1] - target[1]) > 0.3]
        nm = self.navmap
        if not others:
            return nm.geodesic_field(nm.point_goal(*goal), ("follow", round(goal[0], 2), round(goal[1], 2)))
        cx, cy = nm._centres()
        blocked = np.zeros(nm.frame.shape, bool)
        reach = nm.radius + HUMAN_RADIUS_M + 0.05
        for hx, hy in others:
            blocked |= (cx - hx) ** 2 + (cy - hy) ** 2 <= reach ** 2
        around = dataclasses.replace(nm, free=nm.free & ~blocked, _fields={})
        goal_mask = around.point_goal(*goal)
        if not (goal_mask & around.free).any():
            return nm.geodesic_field(nm.point_goal(*goal), ("follow", round(goal[0], 2), round(goal[1], 2)))
        field = around.geodesic_field(goal_mask, "goal")
        if not np.isfinite(around.distance(field, *self._pose_xy)):  # boxed in by people: ignore them
            return nm.geodesic_field(nm.point_goal(*goal), ("follow", round(goal[0], 2), round(goal[1], 2)))
        return field

    def _open_line(self, pose: Pose, target: np.ndarray, dist: float) -> bool:
        """No wall or furniture between the robot and the target (short of its last 0.3 m):
        else it is not "near", whatever the straight distance."""
        if dist < 0.4:
            return True
        fr = self.navmap.frame
        t = np.linspace(0.0, (dist - 0.3) / dist, max(int(dist / 0.025), 2))
        i = np.floor((pose[1] + t * (target[1] - pose[1]) - fr.y0) / fr.cell).astype(np.int64)
        j = np.floor((pose[0] + t * (target[0] - pose[0]) - fr.x0) / fr.cell).astype(np.int64)
        i, j = np.clip(i, 0, fr.shape[0] - 1), np.clip(j, 0, fr.shape[1] - 1)
        return not bool(self.navmap.occ[i, j].any())

    def _goal(self, target: np.ndarray) -> tuple[float, float]:
        """A free point 1.5 m behind the target, else nearer, else the target itself."""
        for back in (BEHIND_M, 1.0, 0.5, 0.0):
            gx = target[0] - math.cos(target[2]) * back
            gy = target[1] - math.sin(target[2]) * back
            if self.navmap.is_free(gx, gy):
                return gx, gy
        return float(target[0]), float(target[1])

"""Greedy geodesic follower: the shortest-path expert, in the scheme of habitat-sim's
GreedyGeodesicFollower.

Each step scores the primitives "k turns, then FORWARD" (k up to 180 degrees either way)
by the geodesic distance they gain on the fast-marching field, simulated with the world's
own `step()`, minus penalties for turning, colliding and passing close to obstacles, and
emits the first action of the best. It STOPs inside its own small radius (0.25-0.5 m),
never the task's success radius, so the data never teaches stopping early. Ties break
toward fewer turns, then left.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from datagen.world.actions import Action, Pose, forward_many, step, turn
from datagen.world.navmap import NavMap

# Primitive k: k > 0 turns left k times, k < 0 turns right; then one FORWARD.
PRIMITIVES = (0, 1, -1, 2, -2, 3, -3, 4, -4, 5, -5, 6)
_TURNS = np.abs(np.array(PRIMITIVES))


@dataclass(frozen=True)
class FollowerParams:
    stop_radius_m: float = 0.35
    turn_penalty_m: float = 0.01  # per turn: prefer fewer turns when the gain is equal
    collision_penalty_m: float = 0.2
    clearance_m: float = 0.1  # extra clearance beyond the robot radius below which...
    clearance_penalty_m: float = 0.04  # ...a move is penalized, up to this much


_HEADINGS: dict[float, np.ndarray] = {}


def primitive_headings(yaw: float) -> np.ndarray:
    """The heading each primitive moves along from `yaw` (order: PRIMITIVES), turned by the
    action model one turn at a time. Cached: a route visits only a few dozen headings."""
    out = _HEADINGS.get(yaw)
    if out is None:
        left, right = [yaw], [yaw]
        for _ in range(6):
            left.append(turn(left[-1], 1))
            right.append(turn(right[-1], -1))
        out = np.array([left[k] if k >= 0 else right[-k] for k in PRIMITIVES])
        out.flags.writeable = False
        if len(_HEADINGS) > 4096:
            _HEADINGS.clear()
        _HEADINGS[yaw] = out
    return out


class GeodesicFollower:
    """Follows one geodesic field (distance to a goal region, metres) to its goal."""

    def __init__(self, navmap: NavMap, params: FollowerParams = FollowerParams()):
        self.navmap, self.params = navmap, params
        self._scored: tuple | None = None  # (pose, where its FORWARD ends) of the last scoring

    def distance(self, field: np.ndarray, pose: Pose) -> float:
        return self.navmap.distance(field, pose[0], pose[1])

    def endpoints(self, pose: Pose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Where each primitive ends (xs, ys, collided), order: PRIMITIVES."""
        return forward_many(float(pose[0]), float(pose[1]), primitive_headings(float(pose[2])), self.navmap)

    def scores(self, field: np.ndarray, pose: Pose, ends=None, here: float | None = None) -> np.ndarray:
        """Geodesic gain of every primitive from pose, less its penalties (order: PRIMITIVES);
        `here`: the pose's own distance on the field, if already known."""
        p = self.params
        if ends is None:
            ends = self.endpoints(pose)
            self._scored = (pose, float(ends[0][0]), float(ends[1][0]))
        xs, ys, hit = ends
        at = self.navmap.distance  # a dozen points: plain floats beat numpy's per-call cost (same values)
        d = np.array([at(field, x, y) for x, y in zip(xs.tolist(), ys.tolist())])
        spare = self.navmap.clearance_points(xs, ys) - self.navmap.radius
        low = np.maximum(0.0, p.clearance_m - spare) / p.clearance_m
        here = self.distance(field, pose) if here is None else here
        if not math.isfinite(here):  # cut off from the goal (a moving goal can do that): gains are moot
            here = 0.0
        out = here - d - p.turn_penalty_m * _TURNS - p.collision_penalty_m * hit - p.clearance_penalty_m * low
        return np.where(np.isfinite(d), out, -np.inf)

    def step(self, pose: Pose, action: int) -> Pose:
        """`step(pose, action)`, reusing where FORWARD ends if `pose` was just scored: the
        same bits, as forward_many treats each heading alone."""
        if action == Action.FORWARD and self._scored is not None and self._scored[0] is pose:
            return Pose(self._scored[1], self._scored[2], float(pose[2]))
        return step(pose, action, self.navmap)[0]

    def best_primitive(self, field: np.ndarray, pose: Pose, here: float | None = None) -> int:
        return PRIMITIVES[int(np.argmax(self.scores(field, pose, here=here)))]  # first max: fewer turns, left first

    def act(self, field: np.ndarray, pose: Pose, stop_radius_m: float | None = None) -> Action:
        """The next action toward the field's goal: STOP inside the stop radius."""
        radius = self.params.stop_radius_m if stop_radius_m is None else stop_radius_m
        here = self.distance(field, pose)
        if here <= radius:
            return Action.STOP
        k = self.best_primitive(field, pose, here)
        if k == 0:
            return Action.FORWARD
        return Action.TURN_LEFT if k > 0 else Action.TURN_RIGHT


@dataclass(frozen=True)
class Waypoint:
    """A point the route must pass: reached within `reach_m` (the last one: STOP there)."""

    x: float
    y: float
    reach_m: float = 0.6
    label: str = ""


class RouteFollower:
    """Reaches each waypoint in turn (no STOP on the way) and STOPs at the last.

    `plan(start, max_steps)` runs the whole route on the navmap and returns the actions
    and poses; it renders nothing.
    """

    def __init__(self, navmap: NavMap, waypoints: list[Waypoint], params: FollowerParams = FollowerParams()):
        if not waypoints:
            raise ValueError("a route needs at least one waypoint")
        self.navmap, self.waypoints = navmap, waypoints
        self.follower = GeodesicFollower(navmap, params)
        self.fields = [navmap.geodesic_field(navmap.point_goal(w.x, w.y), ("point", round(w.x, 4), round(w.y, 4)))
                       for w in waypoints]

    def reference_length(self, start: Pose) -> float:
        """Geodesic length of the reference path: start, then each waypoint in turn."""
        points = [(start[0], start[1])] + [(w.x, w.y) for w in self.waypoints[:-1]]
        return sum(self.navmap.distance(f, x, y) for f, (x, y) in zip(self.fields, points))

    def leg_after(self, pose: Pose, leg: int) -> int:
        """Advance past every waypoint (but the last) that the pose has reached."""
        while leg < len(self.waypoints) - 1 and self.follower.distance(self.fields[leg], pose) <= self.waypoints[leg].reach_m:
            leg += 1
        return leg

    def act(self, pose: Pose, leg: int) -> tuple[Action, int]:
        leg = self.leg_after(pose, leg)
        if leg == len(self.waypoints) - 1:
            return self.follower.act(self.fields[leg], pose), leg
        action = self.follower.act(self.fields[leg], pose, stop_radius_m=-1.0)
        return action, leg

    def plan(self, start: Pose, max_steps: int) -> tuple[list[int], list[Pose], list[int], bool]:
        """(actions, poses before each action, leg index at each step, stopped)."""
        actions, poses, legs = [], [], []
        pose, leg = start, 0
        seen: dict[tuple, int] = {}
        for _ in range(max_steps):
            action, leg = self.act(pose, leg)
            actions.append(int(action))
            poses.append(pose)
            legs.append(leg)
            if action == Action.STOP:
                return actions, poses, legs, True
            state = (round(pose[0], 3), round(pose[1], 3), round(pose[2], 3), leg)
            seen[state] = seen.get(state, 0) + 1
            if seen[state] > 2:  # a loop: the greedy expert is stuck
                break
            pose = self.follower.step(pose, action)
        return actions, poses, legs, False


def face(navmap: NavMap, pose: Pose, x: float, y: float, tolerance_rad: float = math.radians(20)) -> list[Action]:
    """The turns (30 degrees each, by the action model) that bring (x, y) within the tolerance
    of the heading, shortest way round."""
    turns = []
    for _ in range(6):
        rel = math.remainder(math.atan2(y - pose[1], x - pose[0]) - pose[2], 2 * math.pi)
        if abs(rel) <= tolerance_rad:
            break
        a = Action.TURN_LEFT if rel > 0 else Action.TURN_RIGHT
        pose, _ = step(pose, a, navmap)
        turns.append(a)
    return turns


def finish_facing(navmap: NavMap, pose: Pose, x: float, y: float, actions: list, poses: list) -> Pose:
    """Append to a trajectory being built the turns that face (x, y), then STOP."""
    for a in face(navmap, pose, x, y):
        actions.append(int(a))
        poses.append(pose)
        pose, _ = step(pose, a, navmap)
    actions.append(int(Action.STOP))
    poses.append(pose)
    return pose

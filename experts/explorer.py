"""Frontier exploration for ObjectNav, L3MVN-style, on what the agent has seen.

Each step the explored map grows by ray casting the camera's field of view on the navmap's
occluder grid (`visibility.seen_cells`). Frontiers are explored free cells next to unknown
ones, grouped into connected clusters; the agent heads for the cluster with the lowest
cost = geodesic distance - size bonus - room-type prior bonus (toilet -> bathroom, bed ->
bedroom, ...), re-choosing every few steps or on arrival. Once an instance of the target
is in view (inside the field of view, within range, unoccluded), it approaches it, turns to
face it and STOPs within `APPROACH_M` of its footprint. Actions come from the same
primitive-search follower as VLN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from datagen.world.actions import Action, Pose, step
from datagen.world.navmap import NavMap
from experts import visibility
from experts.geodesic import GeodesicFollower, face, finish_facing

PRIOR_ROOM = {"toilet": "bathroom", "bed": "bedroom", "couch": "living room", "tv": "living room"}
APPROACH_M = 0.8  # STOP region: within this of the footprint (success counts 1 m)


@dataclass(frozen=True)
class ExplorerParams:
    replan_every: int = 8
    reach_m: float = 0.5
    size_bonus_m: float = 0.01  # per frontier cell
    prior_bonus_m: float = 2.5
    min_cluster: int = 3


class FrontierExplorer:
    def __init__(self, navmap: NavMap, reachable: np.ndarray, instances: list, category: str,
                 params: ExplorerParams = ExplorerParams(), hfov_deg: float = 90.0):
        self.navmap, self.reachable, self.instances = navmap, reachable, instances
        self.category, self.params, self.hfov = category, params, hfov_deg
        self.follower = GeodesicFollower(navmap)
        self.explored = np.zeros(navmap.frame.shape, bool)
        prior = PRIOR_ROOM.get(category)
        self.prior_rooms = {k for k, r in enumerate(navmap.spec.rooms) if r.type == prior}

    def observe(self, pose: Pose) -> None:
        i, j = visibility.seen_cells(self.navmap, pose, self.hfov)
        self.explored[i, j] = True

    def visible_target(self, pose: Pose):
        seen = [o for o in self.instances if visibility.object_visible(self.navmap, pose, o, self.hfov)]
        return min(seen, key=lambda o: (o.distance_to(pose[0], pose[1]), o.id)) if seen else None

    def frontier_goal(self, pose: Pose) -> tuple[float, float] | None:
        known_free = self.explored & self.reachable
        unknown = (~self.explored).astype(np.uint8)
        near_unknown = cv2.dilate(unknown, np.ones((3, 3), np.uint8)) > 0
        frontier = (known_free & near_unknown).astype(np.uint8)
        n, labels = cv2.connectedComponents(frontier, connectivity=8)
        if n <= 1:
            return None
        here = self.navmap.geodesic_field(self.navmap.point_goal(pose[0], pose[1]),
                                          ("explore-from", round(pose[0], 3), round(pose[1], 3)))
        best, best_cost = None, math.inf
        for k in range(1, n):
            cells = np.argwhere(labels == k)
            if len(cells) < self.params.min_cluster:
                continue
            d = here[cells[:, 0], cells[:, 1]]
            if not np.isfinite(d).any():
                continue
            m = int(np.nanargmin(np.where(np.isfinite(d), d, np.nan)))
            rooms = self.navmap.rooms[cells[:, 0], cells[:, 1]]
            prior = bool(self.prior_rooms) and np.isin(rooms, list(self.prior_rooms)).mean() > 0.5
            cost = float(d[m]) - self.params.size_bonus_m * len(cells) - self.params.prior_bonus_m * prior
            if cost < best_cost - 1e-12:
                best, best_cost = self.navmap.frame.to_world(int(cells[m, 0]), int(cells[m, 1])), cost
        return best

    def plan(self, start: Pose, max_steps: int):
        """(actions, poses before each action, stopped, target object id or None, steps exploring)."""
        actions, poses = [], []
        pose, goal, since, target = start, None, 0, None
        explore_steps = 0
        queued: list[int] = []
        while len(actions) < max_steps:
            self.observe(pose)
            if queued:
                action = queued.pop(0)
            else:
                if target is None:
                    target = self.visible_target(pose)
                if target is not None:
                    action = self._approach(pose, target, queued)
                else:
                    explore_steps += 1
                    if goal is None or since >= self.params.replan_every or \
                            math.hypot(goal[0] - pose[0], goal[1] - pose[1]) < self.params.reach_m:
                        goal, since = self.frontier_goal(pose), 0
                        if goal is None:
                            break  # nothing left to explore
                    field = self.navmap.geodesic_field(self.navmap.point_goal(*goal), ("point", round(goal[0], 4),
                                                                                         round(goal[1], 4)))
                    action = int(self.follower.act(field, pose, stop_radius_m=-1.0))
                    since += 1
            actions.append(int(action))
            poses.append(pose)
            if action == Action.STOP:
                return actions, poses, True, target.id, explore_steps
            pose, _ = step(pose, action, self.navmap)
        return actions, poses, False, target.id if target is not None else None, explore_steps

    def _approach(self, pose: Pose, target, queued: list) -> int:
        region = self.navmap.object_goal(target, APPROACH_M)
        field = self.navmap.geodesic_field(region, ("object", target.id, APPROACH_M))
        i, j = self.navmap.frame.to_cell(pose[0], pose[1])
        if region[i, j]:  # arrived: turn to face the target, then STOP
            turns = [int(a) for a in face(self.navmap, pose, *target.pos)] + [int(Action.STOP)]
            queued.extend(turns[1:])
            return turns[0]
        return int(self.follower.act(field, pose, stop_radius_m=-1.0))


def shortest_to_instance(navmap: NavMap, instances: list, start: Pose, max_steps: int):
    """The comparison expert: straight to the nearest instance, face it, STOP."""
    follower = GeodesicFollower(navmap)
    region = np.zeros(navmap.frame.shape, bool)
    for o in instances:
        region |= navmap.object_goal(o, APPROACH_M)
    field = navmap.geodesic_field(region, ("objects", tuple(o.id for o in instances), APPROACH_M))
    actions, poses, pose = [], [], start
    while len(actions) < max_steps:
        i, j = navmap.frame.to_cell(pose[0], pose[1])
        if region[i, j]:
            near = min(instances, key=lambda o: (o.distance_to(pose[0], pose[1]), o.id))
            finish_facing(navmap, pose, *near.pos, actions, poses)
            return actions, poses, True, near.id
        a = int(follower.act(field, pose, stop_radius_m=-1.0))
        actions.append(a)
        poses.append(pose)
        pose, _ = step(pose, a, navmap)
    return actions, poses, False, None

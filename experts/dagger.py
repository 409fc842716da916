"""The DAgger relabelers: the expert's next 4 actions from wherever the learner has driven.

VLN: for each state the learner visits, the label is what the route follower would do from
there toward the next landmark of the route not yet reached (landmarks are passed in
order and never un-passed). ObjectNav: the shortest way to the nearest instance, face it,
STOP. Both are simulated with the world's own `step()` on the navmap; no pixels. It also says when the learner is lost (farther than LOST_M from the reference
path, or barely moved over STUCK_STEPS steps), so the expert takes over until it is back.
"""

from __future__ import annotations

import math

import numpy as np

from datagen.world.actions import Action, Pose, step
from datagen.world.navmap import NavMap
from experts.geodesic import GeodesicFollower, RouteFollower, Waypoint, face

LOST_M = 3.0  # off the reference path by more than this: lost
# moved less than STUCK_M over STUCK_STEPS steps: stuck. Over 12 steps, a learner turning to and fro
# beside an expert that turns it back was "stuck" so often that in round 3 (beta 0.42) the learner
# drove 54% of the steps instead of 58%; over 24 steps, 59% (12 episodes of the paper recipe's round 3)
STUCK_STEPS, STUCK_M = 24, 0.3
TAKEOVER_STEPS = 6  # once lost, the expert drives at least this long


class _Lost:
    """Lost or stuck, judged against the reference (expert) path; once lost, TAKEOVER_STEPS calls."""

    def __init__(self, reference: list[Pose]):
        self.reference = np.array([(p[0], p[1]) for p in reference], float)
        self._recent: list[tuple[float, float]] = []
        self._takeover = 0

    def lost(self, pose: Pose) -> bool:
        self._recent = (self._recent + [(pose[0], pose[1])])[-STUCK_STEPS:]
        off = float(np.hypot(*(self.reference - (pose[0], pose[1])).T).min()) > LOST_M
        stuck = len(self._recent) == STUCK_STEPS and \
            max(math.dist(self._recent[0], q) for q in self._recent) < STUCK_M
        if off or stuck:
            self._takeover = TAKEOVER_STEPS
            self._recent = []
        if self._takeover > 0:
            self._takeover -= 1
            return True
        return False

    @staticmethod
    def _pad(out: list[int], n: int) -> list[int]:
        return out + [int(Action.STOP)] * (n - len(out))


class Relabeler(_Lost):
    """VLN: toward the next landmark of the route not yet reached."""

    def __init__(self, navmap: NavMap, waypoints: list[tuple[float, float]], reference: list[Pose],
                 reach_m: float = 0.6):
        super().__init__(reference)
        self.navmap = navmap
        self.route = RouteFollower(navmap, [Waypoint(x, y, reach_m) for x, y in waypoints])
        self.leg = 0

    def label(self, pose: Pose, n: int) -> list[int]:
        """The expert's next n actions from `pose` (STOP-padded), advancing the landmark
        progress first. Call once per visited state, in order."""
        self.leg = self.route.leg_after(pose, self.leg)
        out, p, leg = [], pose, self.leg
        for _ in range(n):
            a, leg = self.route.act(p, leg)
            out.append(int(a))
            if a == Action.STOP:
                break
            p, _ = step(p, a, self.navmap)
        return self._pad(out, n)


class ObjectRelabeler(_Lost):
    """ObjectNav: the shortest way to the nearest instance's STOP region, then face it and STOP
    (the `--expert shortest` of the task, from wherever the learner is)."""

    def __init__(self, navmap: NavMap, instances: list, reference: list[Pose], approach_m: float):
        super().__init__(reference)
        self.navmap, self.instances = navmap, instances
        self.region = np.zeros(navmap.frame.shape, bool)
        for o in instances:
            self.region |= navmap.object_goal(o, approach_m)
        self.field = navmap.geodesic_field(self.region, ("objects", tuple(o.id for o in instances), approach_m))
        self.follower = GeodesicFollower(navmap)

    def label(self, pose: Pose, n: int) -> list[int]:
        out, p = [], pose
        while len(out) < n:
            i, j = self.navmap.frame.to_cell(p[0], p[1])
            if self.navmap.frame.inside(i, j) and self.region[i, j]:
                near = min(self.instances, key=lambda o: (o.distance_to(p[0], p[1]), o.id))
                for a in face(self.navmap, p, *near.pos):
                    out.append(int(a))
                out.append(int(Action.STOP))
                break
            a = int(self.follower.act(self.field, p, stop_radius_m=-1.0))
            out.append(a)
            p, _ = step(p, a, self.navmap)
        return self._pad(out[:n], n)

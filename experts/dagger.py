"""The DAgger relabeler: the expert's next 4 actions from wherever the learner has driven.

For each state the learner visits, the label is what the route follower would do from
there toward the next landmark of the route not yet reached (landmarks are passed in
order and never un-passed), simulated with the world's own `step()` on the navmap; no
pixels. It also says when the learner is lost (farther than LOST_M from the reference
path, or barely moved over STUCK_STEPS steps), so the expert takes over until it is back.
"""

from __future__ import annotations

import math

import numpy as np

from datagen.episode import LABEL_LEN
from datagen.world.actions import Action, Pose, step
from datagen.world.navmap import NavMap
from experts.geodesic import RouteFollower, Waypoint

LOST_M = 3.0  # off the reference path by more than this: lost
STUCK_STEPS, STUCK_M = 12, 0.3  # moved less than this over that many steps: stuck
TAKEOVER_STEPS = 6  # once lost, the expert drives at least this long


class Relabeler:
    def __init__(self, navmap: NavMap, waypoints: list[tuple[float, float]], reference: list[Pose],
                 reach_m: float = 0.6):
        self.navmap = navmap
        self.route = RouteFollower(navmap, [Waypoint(x, y, reach_m) for x, y in waypoints])
        self.leg = 0
        self.reference = np.array([(p[0], p[1]) for p in reference], float)
        self._recent: list[tuple[float, float]] = []
        self._takeover = 0

    def label(self, pose: Pose) -> list[int]:
        """The expert's next LABEL_LEN actions from `pose` (STOP-padded), advancing the
        landmark progress first. Call once per visited state, in order."""
        self.leg = self.route.leg_after(pose, self.leg)
        out, p, leg = [], pose, self.leg
        for _ in range(LABEL_LEN):
            a, leg = self.route.act(p, leg)
            out.append(int(a))
            if a == Action.STOP:
                break
            p, _ = step(p, a, self.navmap)
        return out + [int(Action.STOP)] * (LABEL_LEN - len(out))

    def lost(self, pose: Pose) -> bool:
        """Far off the route or stuck; once lost, stays lost for TAKEOVER_STEPS calls."""
        self._recent = (self._recent + [(pose[0], pose[1])])[-STUCK_STEPS:]
        off = float(np.hypot(*(self.reference - (pose[0], pose[1])).T).min()) > LOST_M
        stuck = len(self._recent) == STUCK_STEPS and math.dist(self._recent[0], self._recent[-1]) < STUCK_M \
            and max(math.dist(self._recent[0], q) for q in self._recent) < STUCK_M
        if off or stuck:
            self._takeover = TAKEOVER_STEPS
            self._recent = []
        if self._takeover > 0:
            self._takeover -= 1
            return True
        return False

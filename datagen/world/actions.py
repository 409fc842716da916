"""The action model: one pure function shared by the simulator, every expert and every lookahead.

Actions follow Habitat's ids: STOP=0, FORWARD=1 (0.25 m), TURN_LEFT=2, TURN_RIGHT=3 (30 deg).
Collision rule: FORWARD advances along the heading in 1 cm sub-steps and stops at the last
sub-step whose cell is free in the inflated navmap (no sliding along walls). The agent
therefore never crosses an occupied cell and never moves more than 0.25 m; a blocked move
reports `collided=True`. Turns are exact and never collide. Poses are float64
(x m, y m, yaw rad in (-pi, pi]) and the same inputs always give the same output.
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple, Protocol

import numpy as np

FORWARD_M = 0.25
TURN_RAD = math.radians(30.0)
SUBSTEP_M = 0.01


class Action(IntEnum):
    STOP = 0
    FORWARD = 1
    TURN_LEFT = 2
    TURN_RIGHT = 3


class Pose(NamedTuple):
    x: float
    y: float
    yaw: float


class FreeSpace(Protocol):
    def free_points(self, xs: np.ndarray, ys: np.ndarray) -> np.ndarray: ...


def wrap(yaw: float) -> float:
    """Yaw in (-pi, pi]."""
    out = math.remainder(yaw, 2 * math.pi)
    return math.pi if out == -math.pi else out


def turn(yaw: float, k: int) -> float:
    """The heading after |k| turns, left for k > 0 and right for k < 0, made one at a time."""
    delta = TURN_RAD if k > 0 else -TURN_RAD
    for _ in range(abs(k)):
        yaw = wrap(yaw + delta)
    return yaw


def step(pose: Pose, action: int, navmap: FreeSpace) -> tuple[Pose, bool]:
    """Apply one action. Returns (new pose, collided)."""
    x, y, yaw = float(pose[0]), float(pose[1]), float(pose[2])
    if action == Action.STOP:
        return Pose(x, y, yaw), False
    if action == Action.TURN_LEFT:
        return Pose(x, y, turn(yaw, 1)), False
    if action == Action.TURN_RIGHT:
        return Pose(x, y, turn(yaw, -1)), False
    if action != Action.FORWARD:
        raise ValueError(f"unknown action {action!r}; actions are 0-3 (stop, forward, left, right)")
    xs, ys, hit = forward_many(x, y, np.array([yaw]), navmap)
    return Pose(float(xs[0]), float(ys[0]), yaw), bool(hit[0])


_FRACTIONS = FORWARD_M * np.arange(1, int(round(FORWARD_M / SUBSTEP_M)) + 1) / int(round(FORWARD_M / SUBSTEP_M))


def forward_many(x, y, yaws: np.ndarray, navmap: FreeSpace):
    """FORWARD along several headings at once, from one position or one each: (xs, ys, collided).

    The one implementation of FORWARD: `step` calls it with a single heading, and experts
    call it to score many moves in one go, so both always agree to the last bit.
    """
    clear = getattr(navmap, "clear_around", None)
    if clear is not None and np.ndim(x) == 0 and np.ndim(y) == 0 and clear(float(x), float(y), FORWARD_M):
        # in the open every sub-step is free: the same last sub-step, without checking each
        c, s = np.cos(yaws), np.sin(yaws)
        return x + c * _FRACTIONS[-1], y + s * _FRACTIONS[-1], np.zeros(np.shape(yaws), bool)
    x = np.broadcast_to(np.asarray(x, dtype=float), np.shape(yaws))
    y = np.broadcast_to(np.asarray(y, dtype=float), np.shape(yaws))
    c, s = np.cos(yaws)[:, None], np.sin(yaws)[:, None]
    px, py = x[:, None] + c * _FRACTIONS, y[:, None] + s * _FRACTIONS
    free = navmap.free_points(px, py)
    blocked = ~free
    hit = blocked.any(axis=1)
    first = np.where(hit, blocked.argmax(axis=1), free.shape[1])  # index of the first blocked sub-step
    rows = np.arange(len(yaws))
    last = np.maximum(first - 1, 0)
    xs = np.where(first > 0, px[rows, last], x)
    ys = np.where(first > 0, py[rows, last], y)
    return xs, ys, hit

"""The policy interface: what a learner is told each episode and asked each step."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from datagen.errors import DatagenError


class PolicyError(DatagenError):
    """The policy failed on one episode (server down, garbage answer): the episode is dropped."""


@dataclass(frozen=True)
class EpisodeInfo:
    episode_id: str
    task: str
    instruction: str
    goal: dict = field(default_factory=dict)


class Policy:
    """The interface. `needs_frames = False` lets the driver skip rendering (the expert)."""

    needs_frames = True

    def reset(self, episode: EpisodeInfo) -> None:
        pass

    def act(self, frame: np.ndarray | None, instruction: str) -> list[int]:
        raise NotImplementedError

    def close(self) -> None:
        pass


def check_actions(actions, where: str) -> list[int]:
    """1-4 actions, each 0-3: anything else is the policy's fault, named."""
    if not isinstance(actions, (list, tuple)) or not 1 <= len(actions) <= 4 or \
            not all(isinstance(a, (int, np.integer)) and not isinstance(a, bool) and 0 <= a <= 3 for a in actions):
        raise PolicyError(f"{where} returned {actions!r}; a policy returns 1-4 actions, each 0-3 "
                          "(stop, forward, left, right)")
    return [int(a) for a in actions]

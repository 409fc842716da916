"""The task's expert as a policy, acting from the true pose (no pixels): `datagen eval
--policy expert` must score what the expert scores, which proves the harness right."""

from __future__ import annotations

from datagen.policies.base import EpisodeInfo, Policy


class ExpertPolicy(Policy):
    needs_frames = False
    privileged = True  # the driver hands it the relabeler's label instead of a frame

    def reset(self, episode: EpisodeInfo) -> None:
        self.label = None

    def act(self, frame, instruction: str) -> list[int]:
        return list(self.label)

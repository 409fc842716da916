"""What a task hands to the rollout: an episode planned on the navmap, ready to render.

Planning needs no pixels, so an episode whose expert fails is known (and dropped) before a
single frame is drawn. Labels are the expert's next 4 actions at each step.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from datagen.store.labels import pad
from datagen.world.actions import Pose
from datagen.world.embodiment import Embodiment
from datagen.world.navmap import SceneGrid
from datagen.world.spec import SceneSpec


@dataclass(frozen=True)
class InstructionText:
    instruction_id: str
    source: str  # "generated" | "lowlevel" | "augmented:<backend>"
    style: str  # "r2r" | "rxr" | "objectnav" | ...
    text: str
    mentions: tuple[str, ...] = ()


@dataclass
class EpisodePlan:
    episode_id: str
    task: str
    source: str
    split: str
    index: int
    scene_seed: int | None
    embodiment: Embodiment
    actions: list[int]  # action taken at each step; the last is STOP for a finished episode
    poses: list[Pose]  # pose before each action: the frame of step t is rendered at poses[t]
    instructions: list[InstructionText]
    goal: dict
    success: bool
    metrics: dict  # path_length, geodesic_distance, spl, ... (task-specific extras too)
    expert: str
    labels: list[list[int]] | None = None  # None: the executed actions t..t+3 (expert-driven)
    answer: str | None = None  # EQA: the answer sample's text
    extra: dict = field(default_factory=dict)

    @property
    def instruction(self) -> InstructionText:
        return self.instructions[0]

    def label(self, t: int) -> list[int]:
        if self.labels is not None:
            return list(self.labels[t])
        return pad(self.actions[t:])


@dataclass
class SceneContext:
    """One scene's shared state for the episodes grouped on it."""

    spec: SceneSpec
    grid: SceneGrid
    cache: dict = field(default_factory=dict)

    @classmethod
    def build(cls, spec: SceneSpec) -> "SceneContext":
        return cls(spec, SceneGrid.build(spec))

    def navmap(self, radius: float):
        key = ("navmap", round(radius, 4))
        if key not in self.cache:
            self.cache[key] = self.grid.navmap(radius)
        return self.cache[key]

"""What a task is: one object that says everything the layers above ask of it.

In the spirit of dm_control's composer `Task`: the runner, DAgger, recipes, augmentation,
statistics and the MCAP log never branch on a task's name; they ask the task. A task plans
an episode on the navmap (no pixels), names its experts, its success radius and its DAgger
relabeler (or none), says whether it makes low-level samples, which recipe keys it reads
and how they become slices, and what it adds to statistics and to the MCAP log.

A fifth task is one module with a `Task` subclass and one `register()` call.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from datagen.episode import EpisodePlan, SceneContext
from datagen.errors import ConfigError
from datagen.language import lexicon
from datagen.world.actions import Pose
from datagen.world.embodiment import Embodiment


@dataclass(frozen=True)
class SliceSpec:
    """One slice a task asks of a recipe: its kind, its targets and how samples become episodes."""

    kind: str  # "gt" (expert-driven) | "dagger" (a learner drives, the task's relabeler labels)
    target_samples: int  # what the recipe promises for this slice: nav, low-level and answer samples
    nav_samples: int  # the samples that come one per frame: they set the episode count
    mean_frames: float  # measured frames per episode (bench/episode_lengths.py)
    extra_per_episode: float = 0.0  # samples an episode adds beyond its frames (answers, low-level windows)
    overrides: dict = field(default_factory=dict)  # RolloutConfig fields this slice sets


@dataclass(frozen=True)
class Relabeling:
    """How the expert labels and judges an episode that a learner drives."""

    relabeler: object  # .label(pose, n) -> the expert's next n actions; .lost(pose) -> bool
    goal_distance: Callable[[Pose], float]
    success_m: float
    reference_m: float  # the path length SPL is measured against


class Task:
    name: str = ""
    success_m: float = 1.0
    needs_humans: bool = False  # the scene's model carries the avatars
    experts: tuple[str, ...] = ()  # alternative experts beside "default"
    makes_lowlevel: bool = False  # low-level instruction windows are cut from its trajectories
    has_relabeler: bool = False  # DAgger and `datagen eval` can drive it
    slot_families: tuple[str, ...] = ()  # extra slots augmentation must keep (see language/slots.py)
    mean_frames: float = 50.0  # a recipe's `<name>_mean_frames` when it gives none

    def plan_episode(self, ctx: SceneContext, rng: np.random.Generator, meta: dict, embodiment: Embodiment,
                     max_steps: int, expert: str) -> EpisodePlan:
        """The episode, planned and solved on the navmap; `EpisodeSamplingError` to be retried."""
        raise NotImplementedError

    def relabeling(self, ctx: SceneContext, gt: EpisodePlan) -> Relabeling:
        raise ConfigError(f"task {self.name} has no DAgger relabeler")

    # -- recipes ------------------------------------------------------------------------------
    def recipe_keys(self) -> dict[str, type]:
        """The flat TOML keys this task reads from a recipe, with their types."""
        return {f"{self.name}_samples": int, f"{self.name}_mean_frames": float}

    def slices(self, keys: dict) -> list[SliceSpec]:
        """This task's slices from its recipe keys (absent keys are missing from `keys`)."""
        n = keys.get(f"{self.name}_samples", 0)
        mean = keys.get(f"{self.name}_mean_frames", self.mean_frames)
        return [SliceSpec("gt", n, n, mean)] if n else []

    # -- language, statistics, logs -------------------------------------------------------------
    def rephrase(self, rng: np.random.Generator, text: str, style: str) -> str:
        """One candidate rephrasing of an instruction (the slot check decides if it is kept)."""
        return lexicon.rephrase_route(rng, text)

    def stats_extras(self, metrics: list[dict]) -> dict:
        """Figures beyond SR and SPL from the episodes' metrics (following: FR, collisions)."""
        return {}

    def moving_entities(self, goal: dict) -> Callable[[int], list[dict]] | None:
        """Entity records (world/markup.py) of what moves at step t, for the MCAP log; None: nothing."""
        return None

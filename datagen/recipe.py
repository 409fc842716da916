"""Recipes: a dataset to be made, as flat TOML in `manifests/`, resolved into frozen
dataclasses and cut into shard plans.

A recipe names sample targets per slice (VLN ground truth, DAgger and low-level; ObjectNav;
EQA navigation and answers; following), the render and embodiment settings, the DAgger
learner, and the measured figures that turn targets into episodes (mean frames per episode)
and plans into estimates (frames per core-second, bytes per frame).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from datagen.config import RolloutConfig
from datagen.errors import ConfigError

TASKS = ("vln", "objectnav", "eqa", "follow")


@dataclass(frozen=True)
class Recipe:
    name: str
    vln_gt_samples: int
    vln_dagger_samples: int
    vln_lowlevel_samples: int
    objectnav_samples: int
    eqa_nav_samples: int
    eqa_answer_samples: int
    follow_samples: int
    vln_mean_frames: float
    objectnav_mean_frames: float
    eqa_mean_frames: float
    follow_mean_frames: float
    seed: int = 0
    split: str = "train"
    width: int = 224
    height: int = 224
    hfov_deg: float = 90.0
    camera_height_m: tuple[float, float] = (0.88, 1.25)
    radius_m: tuple[float, float] = (0.1, 0.3)
    max_steps: int = 500
    episodes_per_shard: int = 64
    episodes_per_scene: int = 8
    dagger_policy: str = "expert"
    dagger_rounds: int = 3
    dagger_beta_p: float = 0.75
    dagger_eval_episodes: int = 50
    frames_per_core_second: float = 150.0
    bytes_per_frame: float = 9800.0


@dataclass(frozen=True)
class Slice:
    """One part of the plan: a config, and how many shards of it (per round for DAgger)."""

    task: str
    kind: str  # "gt" | "dagger"
    config: RolloutConfig
    shards: int
    rounds: int
    target_samples: int  # the recipe's target for this slice (nav + low-level + answers)
    planned_samples: int
    planned_frames: int

    @property
    def episodes(self) -> int:
        return self.shards * self.config.episodes_per_shard * self.rounds


def load(path: Path) -> Recipe:
    try:
        data = tomllib.loads(Path(path).read_text())
    except OSError as e:
        raise ConfigError(f"--recipe {path}: {e.strerror}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise ConfigError(f"--recipe {path}: not valid TOML ({e})") from None
    fields = {f.name: f for f in dataclasses.fields(Recipe)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ConfigError(f"--recipe {path}: unknown keys {unknown}; a recipe knows {sorted(fields)}")
    missing = sorted(n for n, f in fields.items() if f.default is dataclasses.MISSING and n not in data)
    if missing:
        raise ConfigError(f"--recipe {path}: missing keys {missing}")
    values = {}
    for name, value in data.items():
        values[name] = _typed(path, name, value, fields[name].type)
    recipe = Recipe(**values)
    for name in ("vln_gt_samples", "vln_dagger_samples", "vln_lowlevel_samples", "objectnav_samples",
                 "eqa_nav_samples", "eqa_answer_samples", "follow_samples", "dagger_eval_episodes"):
        if getattr(recipe, name) < 0:
            raise ConfigError(f"--recipe {path}: {name} must be >= 0, got {getattr(recipe, name)}")
    for name in ("vln_mean_frames", "objectnav_mean_frames", "eqa_mean_frames", "follow_mean_frames",
                 "frames_per_core_second", "bytes_per_frame", "episodes_per_shard", "dagger_rounds"):
        if not getattr(recipe, name) > 0:
            raise ConfigError(f"--recipe {path}: {name} must be > 0, got {getattr(recipe, name)}")
    if recipe.vln_gt_samples and recipe.vln_lowlevel_samples > recipe.vln_gt_samples:
        raise ConfigError(f"--recipe {path}: vln_lowlevel_samples cannot exceed vln_gt_samples")
    base_config(recipe)  # the render/embodiment values are checked where every config is
    return recipe


def _typed(path, name: str, value, kind: str):
    """TOML value -> the field's type, or a ConfigError naming the key."""
    def bad(want: str):
        return ConfigError(f"--recipe {path}: {name} must be {want}, got {value!r}")

    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise bad("a whole number")
        return value
    if kind == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise bad("a number")
        return float(value)
    if kind == "str":
        if not isinstance(value, str):
            raise bad("a string")
        return value
    if kind.startswith("tuple"):
        if not (isinstance(value, list) and len(value) == 2 and all(isinstance(v, (int, float)) and
                                                                    not isinstance(v, bool) for v in value)):
            raise bad("a pair of numbers like [0.1, 0.3]")
        return (float(value[0]), float(value[1]))
    raise bad(kind)


def base_config(recipe: Recipe, task: str = "vln", **extra) -> RolloutConfig:
    return RolloutConfig(task=task, split=recipe.split, seed=recipe.seed, width=recipe.width, height=recipe.height,
                         hfov_deg=recipe.hfov_deg, camera_height_m=recipe.camera_height_m, radius_m=recipe.radius_m,
                         max_steps=recipe.max_steps, episodes_per_scene=recipe.episodes_per_scene, **extra)


def _cut(episodes: int, per_shard: int) -> tuple[int, int]:
    """(shards, episodes per shard) holding at least `episodes`, evenly."""
    shards = max(1, math.ceil(episodes / per_shard))
    return shards, max(1, math.ceil(episodes / shards))


def plan(recipe: Recipe, tasks=TASKS, scale: float = 1.0, policy: str | None = None) -> list[Slice]:
    if not 0 < scale <= 1000:
        raise ConfigError(f"--scale must be > 0 (and at most 1000), got {scale}")
    unknown = set(tasks) - set(TASKS)
    if unknown:
        raise ConfigError(f"unknown task(s) {sorted(unknown)}; use all or one of {', '.join(TASKS)}")
    out = []

    def add(task, kind, target, nav_target, frames_per_ep, extra_per_ep=0.0, rounds=1, **cfg):
        if nav_target <= 0:
            return
        episodes = math.ceil(nav_target * scale / frames_per_ep / rounds)
        shards, per = _cut(episodes, recipe.episodes_per_shard)
        config = base_config(recipe, task, episodes_per_shard=per, **cfg)
        total_eps = shards * per * rounds
        frames = round(total_eps * frames_per_ep)
        out.append(Slice(task, kind, config, shards, rounds, round(target * scale),
                         round(frames + total_eps * extra_per_ep), frames))

    if "vln" in tasks:
        share = recipe.vln_lowlevel_samples / recipe.vln_gt_samples if recipe.vln_gt_samples else 0.0
        add("vln", "gt", recipe.vln_gt_samples + recipe.vln_lowlevel_samples, recipe.vln_gt_samples,
            recipe.vln_mean_frames, recipe.vln_mean_frames * share, lowlevel_share=share)
        learner = policy or recipe.dagger_policy
        add("vln", "dagger", recipe.vln_dagger_samples, recipe.vln_dagger_samples, recipe.vln_mean_frames,
            rounds=recipe.dagger_rounds, lowlevel_share=0.0, policy=learner, dagger_round=1,
            beta_p=recipe.dagger_beta_p, source="dagger-r1")
    if "objectnav" in tasks:
        add("objectnav", "gt", recipe.objectnav_samples, recipe.objectnav_samples, recipe.objectnav_mean_frames)
    if "eqa" in tasks:
        add("eqa", "gt", recipe.eqa_nav_samples + recipe.eqa_answer_samples, recipe.eqa_nav_samples,
            recipe.eqa_mean_frames, 1.0)
    if "follow" in tasks:
        add("follow", "gt", recipe.follow_samples, recipe.follow_samples, recipe.follow_mean_frames)
    return out


def describe(recipe: Recipe, slices: list[Slice], scale: float) -> str:
    """The resolved recipe, the plan per slice, and estimates of frames, bytes and core-hours."""
    lines = [f"recipe {recipe.name} (scale {scale:g}):"]
    for f in dataclasses.fields(Recipe):
        lines.append(f"  {f.name} = {getattr(recipe, f.name)!r}")
    lines += ["", f"{'task':10s} {'slice':8s} {'target':>10s} {'planned':>10s} {'diff':>7s} {'episodes':>9s} "
                  f"{'shards':>7s} {'ep/shard':>8s} {'rounds':>6s} {'frames':>10s}"]
    for s in slices:
        diff = (s.planned_samples - s.target_samples) / max(s.target_samples, 1)
        lines.append(f"{s.task:10s} {s.kind:8s} {s.target_samples:>10,d} {s.planned_samples:>10,d} {diff:>+7.1%} "
                     f"{s.episodes:>9,d} {s.shards:>7,d} {s.config.episodes_per_shard:>8d} {s.rounds:>6d} "
                     f"{s.planned_frames:>10,d}")
    target = sum(s.target_samples for s in slices)
    planned = sum(s.planned_samples for s in slices)
    frames = sum(s.planned_frames for s in slices)
    lines.append(f"{'total':10s} {'':8s} {target:>10,d} {planned:>10,d} "
                 f"{(planned - target) / max(target, 1):>+7.1%} {sum(s.episodes for s in slices):>9,d}")
    gb = frames * recipe.bytes_per_frame / 1e9
    hours = frames / recipe.frames_per_core_second / 3600
    lines += ["", f"estimate: {frames:,d} frames rendered and stored, {gb:,.1f} GB, {hours:,.1f} core-hours "
                  f"(at {recipe.frames_per_core_second:g} frames per core-second, {recipe.bytes_per_frame:g} bytes a "
                  f"frame; measure both with bench/scale.py and bench/pipeline.py)"]
    return "\n".join(lines)

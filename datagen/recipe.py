"""Recipes: a dataset to be made, as flat TOML in `manifests/`, resolved into one frozen
config per slice and cut into shard plans.

A recipe has three kinds of keys: the data settings every slice shares (the `RolloutConfig`
fields in `config.DATA_FLAGS`: resolution, seed, split, embodiment ranges, ...), the sample
targets and measured episode lengths each task reads (`Task.recipe_keys`: `vln_gt_samples`,
`follow_mean_frames`, ...), and the recipe's own (shard size, the DAgger learner and
schedule, the measured speeds that turn plans into estimates). What `plan` returns is what
runs: `describe` prints its config hashes and shard names.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the same parser, from PyPI
    import tomli as tomllib

from datagen.config import DATA_FLAGS, RolloutConfig
from datagen.delivery import DAGGER_FIRST_SHARE, FIRST_SHARE
from datagen.errors import ConfigError
from datagen.identity import scene_count, shard_name
from datagen.learner import TRAINED, round_configs
from datagen.tasks import get_task, names

WORLD_PARTS = 64  # a recipe's slices draw their scenes from this many disjoint parts of a split
_CONFIG_TYPES = {f.name: f.type for f in dataclasses.fields(RolloutConfig) if f.name in DATA_FLAGS}


@dataclass(frozen=True)
class Recipe:
    name: str
    settings: dict = field(default_factory=dict)  # the data settings it sets (RolloutConfig fields)
    targets: dict = field(default_factory=dict)  # the tasks' keys it sets
    episodes_per_shard: int = 64
    dagger_policy: str = TRAINED  # datagen's baseline trained in the run, or a policy of your own
    dagger_rounds: int = 3
    dagger_beta_p: float = 0.75
    dagger_eval_episodes: int = 50
    frames_per_core_second: float = 150.0
    bytes_per_frame: float = 9800.0
    shared_scenes: bool = False  # true: every slice draws from the whole split (slices may share scenes)

    def overridden(self, settings: dict) -> "Recipe":
        """This recipe with some data settings replaced (flags given beside --recipe)."""
        out = dataclasses.replace(self, settings={**self.settings, **settings})
        base_config(out)  # checked where every config is
        return out


_OWN = {f.name: f.type for f in dataclasses.fields(Recipe) if f.name not in ("settings", "targets")}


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
    train_on: tuple[str, ...] = ()  # DAgger: the ground-truth config hashes its trained learner learns from

    @property
    def episodes(self) -> int:
        return self.shards * self.config.episodes_per_shard * self.rounds

    @property
    def first_shards(self) -> int:
        """How many shards each config starts with (`delivery`: top-ups follow from what they
        hold; a later DAgger round starts from the round before's measured length, so its
        first stage is known once that round has run)."""
        share = DAGGER_FIRST_SHARE if self.kind == "dagger" else FIRST_SHARE
        episodes = max(1, math.floor(share * self.shards * self.config.episodes_per_shard))
        return -(-episodes // self.config.episodes_per_shard)

    @property
    def configs(self) -> list[RolloutConfig]:
        """The configs that run: one, or one per DAgger round."""
        if self.kind != "dagger":
            return [self.config]
        return [c for c, _ in round_configs(self.config, self.rounds, self.config.policy, list(self.train_on))]


def task_keys() -> dict[str, type]:
    return {k: t for name in names() for k, t in get_task(name).recipe_keys().items()}


def load(path: Path) -> Recipe:
    try:
        data = tomllib.loads(Path(path).read_text())
    except OSError as e:
        raise ConfigError(f"--recipe {path}: {e.strerror}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise ConfigError(f"--recipe {path}: not valid TOML ({e})") from None
    tasks = task_keys()
    known = set(_OWN) | set(_CONFIG_TYPES) | set(tasks)
    unknown = sorted(set(data) - known)
    if unknown:
        raise ConfigError(f"--recipe {path}: unknown keys {unknown}; a recipe knows {sorted(known)}")
    if "name" not in data or not any(k.endswith("_samples") for k in data):
        raise ConfigError(f"--recipe {path}: missing keys: a recipe has a name and at least one sample target "
                          f"(one of {sorted(k for k in tasks if k.endswith('_samples'))})")
    own = {k: _typed(path, k, v, _OWN[k]) for k, v in data.items() if k in _OWN}
    settings = {k: _typed(path, k, v, _CONFIG_TYPES[k]) for k, v in data.items() if k in _CONFIG_TYPES}
    targets = {k: _typed(path, k, v, tasks[k]) for k, v in data.items() if k in tasks}
    recipe = Recipe(settings=settings, targets=targets, **own)
    for name, v in targets.items():
        if name.endswith("_samples") and v < 0:
            raise ConfigError(f"--recipe {path}: {name} must be >= 0, got {v}")
        if not name.endswith("_samples") and not v > 0:
            raise ConfigError(f"--recipe {path}: {name} must be > 0, got {v}")
    if recipe.dagger_eval_episodes < 0:
        raise ConfigError(f"--recipe {path}: dagger_eval_episodes must be >= 0, got {recipe.dagger_eval_episodes}")
    for name in ("frames_per_core_second", "bytes_per_frame", "episodes_per_shard", "dagger_rounds"):
        if not getattr(recipe, name) > 0:
            raise ConfigError(f"--recipe {path}: {name} must be > 0, got {getattr(recipe, name)}")
    try:
        base_config(recipe)  # the data settings are checked where every config is
        for name in names():
            get_task(name).slices(_keys_of(recipe, name))
    except ConfigError as e:
        raise ConfigError(f"--recipe {path}: {e}") from None
    return recipe


def _typed(path, name: str, value, kind):
    """TOML value -> the field's type, or a ConfigError naming the key."""
    kind = kind if isinstance(kind, str) else kind.__name__

    def bad(want: str):
        return ConfigError(f"--recipe {path}: {name} must be {want}, got {value!r}")

    if kind == "bool":
        if not isinstance(value, bool):
            raise bad("true or false")
        return value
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


def base_config(recipe: Recipe, task: str | None = None, **extra) -> RolloutConfig:
    """The recipe's data settings as a config of `task` (RolloutConfig's default task if None)."""
    return RolloutConfig(**({"task": task} if task is not None else {}), **recipe.settings, **extra)


def _keys_of(recipe: Recipe, task: str) -> dict:
    return {k: recipe.targets[k] for k in get_task(task).recipe_keys() if k in recipe.targets}


def _cut(episodes: int, per_shard: int) -> tuple[int, int]:
    """(shards, episodes per shard) holding at least `episodes`, evenly."""
    shards = max(1, math.ceil(episodes / per_shard))
    return shards, max(1, math.ceil(episodes / shards))


def plan(recipe: Recipe, tasks=None, scale: float = 1.0, policy: str | None = None) -> list[Slice]:
    """Every slice of the recipe (of `tasks`, default all registered), scaled."""
    if not 0 < scale <= 1000:
        raise ConfigError(f"--scale must be > 0 (and at most 1000), got {scale}")
    tasks = names() if tasks is None else tuple(tasks)
    unknown = set(tasks) - set(names())
    if unknown:
        raise ConfigError(f"unknown task(s) {sorted(unknown)}; use all or one of {', '.join(names())}")
    learner = policy or recipe.dagger_policy
    if learner == "expert":
        raise ConfigError("a recipe's DAgger slice cannot have the expert as its learner: the expert drives every "
                          "step, so the slice would repeat the ground truth frame for frame; use "
                          f"{TRAINED!r} (datagen's baseline, trained in the run) or a policy of your own")
    out, truth = [], {}
    part = 0  # each slice (each DAgger round) gets a part of the world of its own, whichever tasks run
    for task in names():
        for spec in get_task(task).slices(_keys_of(recipe, task)):
            if spec.nav_samples <= 0:
                continue
            dagger = spec.kind == "dagger"
            first_part, part = part, part + (recipe.dagger_rounds if dagger else 1)
            if task not in tasks:
                continue
            rounds = recipe.dagger_rounds if dagger else 1
            episodes = math.ceil(spec.nav_samples * scale / spec.mean_frames / rounds)
            shards, per = _cut(episodes, recipe.episodes_per_shard)
            extra = dict(spec.overrides)
            if not recipe.shared_scenes:
                extra["scene_part"] = (first_part, WORLD_PARTS)
            if dagger:
                extra |= {"policy": learner, "dagger_round": 1, "beta_p": recipe.dagger_beta_p, "source": "dagger-r1"}
            config = base_config(recipe, task, episodes_per_shard=per, **extra)
            train_on = ()
            if dagger:
                train_on = (truth[task],) if task in truth else ()
                config = round_configs(config, 1, learner, list(train_on))[0][0]
            else:
                truth[task] = config.config_hash
            total_eps = shards * per * rounds
            frames = round(total_eps * spec.mean_frames)
            out.append(Slice(task, spec.kind, config, shards, rounds, round(spec.target_samples * scale),
                             round(frames + total_eps * spec.extra_per_episode), frames, train_on))
    if part > WORLD_PARTS and not recipe.shared_scenes:
        raise ConfigError(f"a recipe of {part} slices and DAgger rounds cannot give each its own part of the "
                          f"{WORLD_PARTS} parts of a split's scenes; set shared_scenes = true")
    return out


def describe(recipe: Recipe, slices: list[Slice], scale: float) -> str:
    """The resolved recipe, the plan per slice, what runs (config hashes and shard names),
    and estimates of frames, bytes and core-hours."""
    lines = [f"recipe {recipe.name} (scale {scale:g}):"]
    resolved = base_config(recipe)
    for name in DATA_FLAGS:
        lines.append(f"  {name} = {getattr(resolved, name)!r}" + ("" if name in recipe.settings else "  (default)"))
    for name, value in sorted(recipe.targets.items()):
        lines.append(f"  {name} = {value!r}")
    for f in _OWN:
        if f != "name":
            lines.append(f"  {f} = {getattr(recipe, f)!r}")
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
    lines += ["", f"what runs (config hash, distinct scenes: the shards of the first stage, {FIRST_SHARE:.0%} of the "
                  f"episodes, {DAGGER_FIRST_SHARE:.0%} for DAgger; top-ups to each target follow from what they "
                  "deliver):"]
    total = 0
    for s in slices:
        for c in s.configs:
            scenes = scene_count(c, s.shards * c.episodes_per_shard)
            total += scenes
            first, last = shard_name(c, 0), shard_name(c, s.first_shards - 1)
            lines.append(f"  {s.task} {c.source}: {c.config_hash[:8]}, {scenes:,d} scenes: {first}"
                         + (f" .. {last}" if s.first_shards > 1 else ""))
    if recipe.shared_scenes:
        lines.append(f"  slices share the split's scenes (shared_scenes = true): up to {total:,d} scenes")
    else:  # parts of the split of their own: disjoint by construction
        lines.append(f"  {total:,d} distinct scenes in all; 0 shared between slices")
    gb = frames * recipe.bytes_per_frame / 1e9
    hours = frames / recipe.frames_per_core_second / 3600
    lines += ["", f"estimate: {frames:,d} frames rendered and stored, {gb:,.1f} GB, {hours:,.1f} core-hours "
                  f"(at {recipe.frames_per_core_second:g} frames per core-second, {recipe.bytes_per_frame:g} bytes a "
                  f"frame; measure both with bench/scale.py and bench/pipeline.py)"]
    return "\n".join(lines)

"""Tasks, one module each, in one explicit table: name -> module.

A task module exposes `NAME` and `plan_episode(ctx, rng, meta, embodiment, max_steps)`
returning an `EpisodePlan` (or raising `EpisodeSamplingError` to have the episode retried).
Adding a task touches this table, its module and a recipe; nothing else.
"""

from __future__ import annotations

from types import ModuleType

from datagen.errors import ConfigError
from datagen.tasks import eqa, follow, objectnav, vln

TASKS: dict[str, ModuleType] = {"vln": vln, "objectnav": objectnav, "eqa": eqa, "follow": follow}


def get_task(name: str) -> ModuleType:
    if name not in TASKS:
        raise ConfigError(f"unknown task {name!r}; known tasks: {', '.join(TASKS)}")
    return TASKS[name]

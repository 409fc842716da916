"""The one table of tasks: name -> `Task` object (see `base.py` for what a task says).

The four built-in tasks are registered here; a task of your own is one module whose
import calls `register(MyTask())`. Worker and planner processes are started with `spawn`,
so the runner hands them `plugin_modules()` to import before they plan anything.
"""

from __future__ import annotations

import importlib

from datagen.errors import ConfigError
from datagen.tasks import eqa, follow, objectnav, vln
from datagen.tasks.base import Relabeling, SliceSpec, Task

TASKS: dict[str, Task] = {t.name: t for t in (vln.TASK, objectnav.TASK, eqa.TASK, follow.TASK)}
_PLUGINS: list[str] = []  # modules outside this package that registered a task

__all__ = ["TASKS", "Relabeling", "SliceSpec", "Task", "get_task", "names", "plugin_modules", "register",
           "load_plugins"]


def register(task: Task) -> Task:
    """Add a task to the table (again under the same name: replaced)."""
    if not isinstance(task, Task) or not task.name.isalpha() or not task.name.islower():
        raise ConfigError(f"a task is a datagen.tasks.Task with a lowercase name of letters, got {task!r}")
    TASKS[task.name] = task
    module = type(task).__module__
    if not module.startswith("datagen.tasks.") and module not in _PLUGINS:
        _PLUGINS.append(module)
    return task


def get_task(name: str) -> Task:
    if name not in TASKS:
        raise ConfigError(f"unknown task {name!r}; known tasks: {', '.join(TASKS)}")
    return TASKS[name]


def names() -> tuple[str, ...]:
    return tuple(TASKS)


def plugin_modules() -> tuple[str, ...]:
    return tuple(_PLUGINS)


def load_plugins(modules) -> None:
    """Import the modules that register tasks (in a freshly spawned process)."""
    for module in modules:
        importlib.import_module(module)

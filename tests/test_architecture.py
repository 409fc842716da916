"""The layers as DESIGN draws them, checked on the source: every import (those inside
functions too) at module top, no import cycle, arrows that point down, no file outside
`datagen/tasks/` that branches on a task's name, and a short orchestration floor."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from datagen.tasks import TASKS

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("datagen", "experts")
OPTIONAL = {"ray", "matplotlib", "matplotlib.pyplot"}  # extras, imported where they are used
ORCHESTRATION = ["datagen/runner.py", "datagen/dagger.py", "datagen/recipe.py", "datagen/config.py", "datagen/mix.py",
                 "datagen/delivery.py", "datagen/learner.py", "datagen/shard.py", "datagen/planning.py",
                 "datagen/drivers.py", "datagen/identity.py", "datagen/evaluate.py",
                 *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "datagen/cli").glob("*.py")),
                 *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "datagen/executors").glob("*.py"))]

# layer -> the internal modules (prefixes) it may import
ALLOWED = {
    "datagen.world": ("datagen.world", "datagen.errors", "datagen.rng"),
    "datagen.store": ("datagen.store", "datagen.errors"),
    "experts": ("experts", "datagen.world.actions", "datagen.world.navmap", "datagen.world.spec",
                "datagen.world.humans", "datagen.world.embodiment", "datagen.errors", "datagen.rng"),
    "datagen.language": ("datagen.language", "datagen.world", "datagen.store.labels", "datagen.store.layout",
                         "datagen.errors", "datagen.rng", "datagen.net"),
    "datagen.policies": ("datagen.policies", "datagen.store", "datagen.errors", "datagen.net", "datagen.progress"),
}
# the renderer and what only a simulator needs, never seen by planners
RENDERER = ("datagen.world.sim", "datagen.world.mjcf", "datagen.world.preview", "mujoco")


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


MODULES = _modules()


def _imports(path: Path) -> list[tuple[str, bool, int]]:
    """(module imported, at module top, line) for every import in a file."""
    tree = ast.parse(path.read_text())
    top = {id(n) for n in tree.body}
    for n in tree.body:  # a module-level try (an optional fallback) is module top too
        if isinstance(n, ast.Try):
            top |= {id(m) for part in (n.body, *[h.body for h in n.handlers]) for m in part}
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, id(node) in top, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            for a in node.names:  # `from pkg import sub` imports the submodule pkg.sub
                name = f"{node.module}.{a.name}"
                out.append((name if name in MODULES else node.module, id(node) in top, node.lineno))
    return out


def _internal(name: str) -> str | None:
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def test_every_import_is_at_module_top():
    inside = [f"{MODULES[m].relative_to(ROOT)}:{line} imports {name}" for m in MODULES
              for name, at_top, line in _imports(MODULES[m]) if not at_top and name not in OPTIONAL]
    assert not inside, "\n".join(inside)


def test_no_import_cycle():
    graph = {m: {t for name, _, _ in _imports(MODULES[m]) if (t := _internal(name)) and t != m} for m in MODULES}
    state: dict[str, int] = {}

    def visit(m, trail):
        state[m] = 1
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                raise AssertionError("import cycle: " + " -> ".join(trail[trail.index(n):] + [n]))
            if n not in state:
                visit(n, trail + [n])
        state[m] = 2

    for m in sorted(MODULES):
        if m not in state:
            visit(m, [m])


@pytest.mark.parametrize("layer", sorted(ALLOWED))
def test_arrows_point_down(layer):
    bad = []
    for m, path in MODULES.items():
        if m != layer and not m.startswith(layer + "."):
            continue
        for name, _, line in _imports(path):
            target = _internal(name)
            if target is None:
                continue
            if not any(target == a or target.startswith(a + ".") for a in ALLOWED[layer]):
                bad.append(f"{path.relative_to(ROOT)}:{line} imports {target}")
            if layer == "experts" and target.startswith(RENDERER):
                bad.append(f"{path.relative_to(ROOT)}:{line}: an expert imports the renderer ({target})")
    assert not bad, "\n".join(bad)


def test_consumers_take_the_vocabulary_from_the_data_contract():
    for rel in ("datagen/export", "datagen/stats.py", "datagen/view.py"):
        for path in [ROOT / rel] if rel.endswith(".py") else (ROOT / rel).rglob("*.py"):
            assert "datagen.world.actions" not in {n for n, _, _ in _imports(path)}, path


def test_planners_and_configs_load_no_renderer():
    code = ("import sys; import experts.geodesic, experts.explorer, experts.follower, experts.dagger, "
            "datagen.config, datagen.language.lowlevel, datagen.tasks, datagen.store; "
            "print(sorted(m for m in ('mujoco', 'datagen.world.sim') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.strip() == "[]"


def test_the_reader_loads_no_simulator():
    code = ("import sys; import datagen.store; "
            "print(sorted(m for m in ('mujoco', 'ompl', 'skfmm', 'datagen.world', 'datagen.tasks') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.strip() == "[]"


def _task_branches(path: Path) -> list[str]:
    """Comparisons of something with a task's name: `task == "vln"`, `x in ("vln", "eqa")`."""
    names = set(TASKS)
    hits = []
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.Compare):
            continue
        for side in [node.left, *node.comparators]:
            consts = side.elts if isinstance(side, (ast.Tuple, ast.List, ast.Set)) else [side]
            if any(isinstance(c, ast.Constant) and c.value in names for c in consts):
                hits.append(f"{path}:{node.lineno}")
    return hits


def test_no_file_outside_tasks_branches_on_a_task_name():
    hits = [h for m, path in MODULES.items() if not m.startswith("datagen.tasks") for h in _task_branches(path)]
    assert not hits, "\n".join(hits)


def test_the_check_finds_a_branch(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text('def f(task):\n    return task == "follow" or task in ("vln", "x")\n')
    assert len(_task_branches(probe)) == 2


@pytest.mark.parametrize("rel", ORCHESTRATION)
def test_orchestration_files_stay_short(rel):
    n = len((ROOT / rel).read_text().splitlines())
    assert n <= 400, f"{rel}: {n} lines"

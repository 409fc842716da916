"""A task of one's own is one module, one registration and one recipe key: it runs through
the recipe planner, rollout (in the planner and worker processes too), validate and stats."""

from __future__ import annotations

import pyarrow.parquet as pq

import tests.roomnav_task  # noqa: F401  (registers the task, as a user's plugin module would)
from datagen import cli, stats
from datagen.store.reader import open_dataset
from tests.helpers import read_all, same_data

RECIPE = """name = "rooms"
width = 64
height = 48
max_steps = 200
episodes_per_shard = 2
episodes_per_scene = 2
roomnav_samples = 100
"""


def test_a_fifth_task_runs_through_recipe_rollout_validate_and_stats(tmp_path, capsys):
    path = tmp_path / "rooms.toml"
    path.write_text(RECIPE)
    out = tmp_path / "rooms"
    assert cli.main(["rollout", "--recipe", str(path), "--dry-run"]) == 0
    planned = {n for ln in capsys.readouterr().out.splitlines() if "roomnav gt:" in ln
               for n in ln.split(": ")[-1].split(" .. ")}
    # one worker: the planner process imports the plugin before it plans
    assert cli.main(["rollout", "--recipe", str(path), "--out", str(out), "--quiet", "--workers", "1"]) == 0
    assert cli.main(["validate", str(out)]) == 0
    names = sorted(d.name for d in (out / "shards").iterdir() if not d.name.startswith("."))
    assert planned and planned <= set(names) and names[0].startswith("roomnav-gt-train-")  # what --dry-run named
    assert 100 <= read_all(out, "samples").num_rows <= 100 + 60  # delivered: the target, within an episode
    s = stats.compute(out)
    assert s["tasks"]["roomnav"]["episodes"] == read_all(out, "episodes").num_rows >= 2
    assert s["tasks"]["roomnav"]["expert"]["SR"] == 1.0
    texts = {x.instruction for x in open_dataset(out).samples()}
    assert texts and all(t.startswith("Go to the ") for t in texts)
    # a pool of spawned workers imports it too, and makes the same shards
    pool = tmp_path / "pool"
    assert cli.main(["rollout", "--recipe", str(path), "--out", str(pool), "--quiet", "--workers", "2"]) == 0
    assert same_data(out, pool)
    goal = pq.read_table(out / "shards" / names[0] / "episodes.parquet", columns=["goal"]).column(0)[0].as_py()
    assert '"type": "room"' in goal


def test_a_task_without_a_relabeler_is_refused_by_dagger(tmp_path, capsys):
    assert cli.main(["dagger", "--task", "roomnav", "--policy", "expert", "--out", str(tmp_path / "d"), "--quiet"]) == 2
    assert "no DAgger relabeler" in capsys.readouterr().err

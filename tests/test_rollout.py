"""`datagen rollout --task vln`: files, sample semantics, determinism, resume, locking, bad input."""

import json
import os
import signal
import subprocess
import sys
import time

import cv2
import numpy as np
import pyarrow.parquet as pq
import pytest

from datagen import cli
from datagen.config import RolloutConfig
from datagen.store import layout
from datagen.store.lock import OutputLock
from tests.helpers import read_all, same_data

from tests.conftest import SMALL, rollout


def test_shards_have_every_file_and_manifest(reference):
    shards = sorted(p for p in (reference / "shards").iterdir())
    assert len(shards) == 2
    for d in shards:
        assert layout.ShardName.parse(d.name) is not None
        assert sorted(p.name for p in d.iterdir()) == ["episodes.parquet", "frames.parquet", "instructions.parquet",
                                                       "manifest.json", "samples.parquet"]
        m = json.loads((d / "manifest.json").read_text())
        for fname, info in m["files"].items():
            assert (d / fname).stat().st_size == info["bytes"]
        assert m["counts"]["samples"] == pq.read_metadata(d / "samples.parquet").num_rows
    top = json.loads((reference / "manifest.json").read_text())
    assert set(top["shards"]) == {d.name for d in shards} and top["runs"][0]["config"]["task"] == "vln"


def test_sample_semantics(reference):
    samples = read_all(reference, "samples").to_pylist()
    episodes = {e["episode_id"]: e for e in read_all(reference, "episodes").to_pylist()}
    frames = read_all(reference, "frames")
    assert len({s["sample_id"] for s in samples}) == len(samples)
    by_episode = {}
    for s in samples:
        ep = episodes[s["episode_id"]]
        assert 0 <= s["start_step"] <= s["step"] < ep["num_frames"]
        by_episode.setdefault(s["episode_id"], []).append(s)
    actions = {}
    for row in frames.select(["episode_id", "step", "action"]).to_pylist():
        actions.setdefault(row["episode_id"], []).append(row["action"])
    for eid, rows in by_episode.items():
        acts = actions[eid]
        assert acts[-1] == 0 and 0 not in acts[:-1]  # STOP ends the episode, and only at the end
        last = max(rows, key=lambda r: r["step"])
        assert episodes[eid]["success"] and last["actions"] == [0, 0, 0, 0]
        for r in rows:  # the label is the executed actions T..T+3, padded with STOP
            if r["kind"] == "lowlevel":  # a window S..E: its remaining actions, then STOP
                end = max(x["step"] for x in rows if x["kind"] == "lowlevel" and x["start_step"] == r["start_step"])
                expect = (acts[r["step"]:end] + [0, 0, 0, 0])[:4]
            else:
                expect = (acts[r["step"]:r["step"] + 4] + [0, 0, 0, 0])[:4]
            assert r["actions"] == expect
    rgb = frames.column("rgb")[0].as_py()
    img = cv2.imdecode(np.frombuffer(rgb, np.uint8), cv2.IMREAD_COLOR)
    assert img.shape == (48, 64, 3)


def test_frames_layout_one_row_group_per_episode(reference):
    d = sorted((reference / "shards").iterdir())[0]
    meta = pq.read_metadata(d / "frames.parquet")
    assert meta.num_row_groups == pq.read_metadata(d / "episodes.parquet").num_rows
    rgb = meta.row_group(0).column(meta.schema.names.index("rgb"))
    assert rgb.compression == "UNCOMPRESSED" and not rgb.is_stats_set


def test_same_command_same_bytes_and_layouts_agree(reference, tmp_path):
    again = tmp_path / "again"
    assert rollout(again, "--shards", "2", "--episodes-per-shard", "2", "--workers", "2") == 0
    assert same_data(reference, again)
    one = tmp_path / "one"
    assert rollout(one, "--shards", "1", "--episodes-per-shard", "4", "--workers", "1") == 0
    assert read_all(reference, "samples").equals(read_all(one, "samples"))
    assert read_all(reference, "frames").equals(read_all(one, "frames"))


def test_a_lone_core_plans_inline_with_the_same_data(reference, tmp_path):
    """On one usable core (taskset, a 1-CPU cluster slot) a planner process would only
    compete with the renderer: the runner plans inline, and the data do not change."""
    code = ("import os, sys; os.sched_setaffinity(0, {min(os.sched_getaffinity(0))}); "
            "from datagen import cli, planning; from datagen.executors import usable_cores; "
            "assert usable_cores() == 1; "
            "planning.Planner.get = None; "  # calling it would fail: nothing may start a planner
            "sys.exit(cli.main(sys.argv[1:]))")
    out = tmp_path / "lone"
    cmd = [sys.executable, "-c", code, "rollout", "--out", str(out), *SMALL, "--shards", "2",
           "--episodes-per-shard", "2"]
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    assert same_data(reference, out)


def test_kill_then_resume_equals_uninterrupted(reference, tmp_path):
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "datagen.cli", "rollout", "--out", str(out), *SMALL, "--shards", "2",
           "--episodes-per-shard", "2", "--workers", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline:  # kill as soon as the first shard has landed
        if (out / "shards").exists() and any(not p.name.startswith(".") for p in (out / "shards").iterdir()):
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    landed = [p for p in (out / "shards").iterdir() if not p.name.startswith(".")]
    assert len(landed) == 1
    # without --resume the finished shard is not silently reused
    assert rollout(out, "--shards", "2", "--episodes-per-shard", "2", "--workers", "1") == 2
    assert rollout(out, "--shards", "2", "--episodes-per-shard", "2", "--workers", "1", "--resume") == 0
    assert same_data(reference, out)
    assert not any(p.name.startswith(".") for p in (out / "shards").iterdir())
    # a changed config does not reuse the old shards
    assert rollout(out, "--shards", "2", "--episodes-per-shard", "2", "--workers", "1", "--resume", "--seed", "1") == 0
    assert len(list((out / "shards").iterdir())) == 4


def test_second_run_on_same_output_is_refused(tmp_path, capsys):
    out = tmp_path / "locked"
    out.mkdir()
    with OutputLock(out):
        assert rollout(out, "--shards", "1", "--episodes-per-shard", "1") == 2
    err = capsys.readouterr().err
    assert "another datagen run" in err and len(err.strip().splitlines()) == 1
    assert not (out / "shards").exists() or not list((out / "shards").iterdir())


@pytest.mark.parametrize("argv, needle", [
    (["--task", "fly"], "unknown task 'fly'"),
    (["--shards", "0"], "--shards"),
    (["--shards", "many"], "--shards"),
    (["--split", "dev"], "unknown split"),
])
def test_bad_input_is_one_line_exit_2_nothing_written(argv, needle, tmp_path, capsys):
    out = tmp_path / "bad"
    assert cli.main(["rollout", "--out", str(out), "--quiet", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_unwritable_out_is_a_clear_error(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert cli.main(["rollout", "--out", str(blocker / "sub"), "--quiet"]) == 2
    assert "cannot create output directory" in capsys.readouterr().err


def test_config_hash_ignores_layout_only_fields():
    a = RolloutConfig(episodes_per_shard=2)
    assert a.config_hash == RolloutConfig(episodes_per_shard=2).config_hash
    assert a.config_hash != RolloutConfig(episodes_per_shard=2, seed=1).config_hash

"""Recipes at paper scale (plans within 2% of the paper), the smoke recipe end to end, the
Ray executor against the local one, and the Uni-NaVid export read back with PyAV."""

from __future__ import annotations

import json
from pathlib import Path

import av
import cv2
import numpy as np
import pytest

from datagen import cli, learner, recipe
from datagen.config import RolloutConfig
from datagen.identity import scene_seed, shard_name
from datagen.store.reader import open_dataset
from tests.conftest import rollout
from tests.helpers import read_all

MANIFESTS = Path(__file__).resolve().parents[1] / "manifests"
# Uni-NaVid's evaluation prompt, as the paper's code has it (DESIGN section 9), typed out here on purpose
REFERENCE_PROMPT = ("Imagine you are a robot programmed for navigation tasks. You have been given a video of historical "
                    "observations and an image of the current observation <image>. Your assigned task is: '{}'. "
                    "Analyze this series of images to determine your next four actions. The predicted action should "
                    "be one of the following: forward, left, right, or stop.")
PAPER = {"vln": 640_000 + 1_690_000 + 70_000, "objectnav": 483_000, "eqa": 240_000 + 10_000, "follow": 544_000}


def test_paper_recipe_plans_within_two_percent(capsys):
    r = recipe.load(MANIFESTS / "uninavid-3.6m.toml")
    slices = recipe.plan(r)
    for task, want in PAPER.items():
        got = sum(s.planned_samples for s in slices if s.task == task)
        assert abs(got - want) / want <= 0.02, (task, got, want)
    assert cli.main(["rollout", "--recipe", str(MANIFESTS / "uninavid-3.6m.toml"), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "core-hours" in out and "dagger" in out and "GB" in out


@pytest.mark.parametrize("text, message", [
    ('name = "x"\nbogus = 1\n', "unknown keys ['bogus']"),
    ('name = "x"\n', "missing keys"),
    ("[table]\nname = 1\n", "unknown keys ['table']"),
    ("name = = 2", "not valid TOML"),
])
def test_bad_recipes_are_one_line_errors(tmp_path, capsys, text, message):
    path = tmp_path / "r.toml"
    path.write_text(text)
    assert cli.main(["rollout", "--recipe", str(path), "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_bad_recipe_values(tmp_path, capsys):
    base = (MANIFESTS / "smoke.toml").read_text()
    for old, new, message in (("follow_samples = 340", "follow_samples = -3", "follow_samples must be >= 0"),
                              ("width = 96", 'width = "wide"', "width must be a whole number"),
                              ("radius_m = [0.1, 0.3]", "radius_m = [0.1]", "radius_m must be a pair")):
        path = tmp_path / "r.toml"
        path.write_text(base.replace(old, new))
        assert cli.main(["rollout", "--recipe", str(path), "--dry-run"]) == 2
        assert message in capsys.readouterr().err


def _planned_shards(text: str) -> set[str]:
    """Every shard name `--dry-run` says will run (first .. last of each config)."""
    out = set()
    for ln in text.splitlines():
        if ln.startswith("  ") and "-0000" in ln and ": " in ln:
            first, _, last = ln.split(": ")[-1].partition(" .. ")
            out |= {first, last} if last else {first}
    return out


def test_smoke_recipe_runs_what_its_dry_run_prints_with_flags_beside_it(tmp_path, capsys):
    """All four tasks and DAgger; `--width 64 --height 64` beside the recipe shapes every slice,
    is printed, recorded and hashed; the shards that land are the ones `--dry-run` named."""
    out = tmp_path / "smoke"
    flags = ["--recipe", str(MANIFESTS / "smoke.toml"), "--task", "all", "--width", "64", "--height", "64"]
    assert cli.main(["rollout", *flags, "--dry-run"]) == 0
    printed = capsys.readouterr().out
    assert "beside the recipe: width = 64, height = 64" in printed and "width = 64\n" in printed
    planned = _planned_shards(printed)
    assert cli.main(["rollout", *flags, "--out", str(out), "--quiet", "--workers", "1"]) == 0
    assert cli.main(["validate", str(out)]) == 0
    landed = {d.name for d in (out / "shards").iterdir()}
    assert planned <= landed and {n.rsplit("-", 1)[0] for n in landed} == {n.rsplit("-", 1)[0] for n in planned}
    shards = [json.loads((d / "manifest.json").read_text()) for d in (out / "shards").iterdir()]
    assert {m["task"] for m in shards} == {"vln", "objectnav", "eqa", "follow"}
    assert any(m["source"] == "dagger-r1" for m in shards)
    assert all(m["config"]["width"] == 64 and m["config"]["episodes_per_scene"] == 4 for m in shards)
    episodes = read_all(out, "episodes").to_pylist()
    worlds: dict[int, set] = {}
    for e in episodes:
        worlds.setdefault(e["scene_seed"], set()).add((e["task"], e["source"]))
    assert all(len(v) == 1 for v in worlds.values())  # no two slices share a scene
    frame = read_all(out, "frames").column("rgb")[0].as_py()
    assert cv2.imdecode(np.frombuffer(frame, np.uint8), cv2.IMREAD_COLOR).shape == (64, 64, 3)


def test_paper_recipe_dry_run_names_the_configs_every_round_runs(capsys):
    r = recipe.load(MANIFESTS / "uninavid-3.6m.toml")
    assert cli.main(["rollout", "--recipe", str(MANIFESTS / "uninavid-3.6m.toml"), "--dry-run"]) == 0
    printed = capsys.readouterr().out
    truth = {s.task: s.config.config_hash for s in recipe.plan(r) if s.kind == "gt"}
    for s in recipe.plan(r):
        for k, c in enumerate(s.configs, start=1):
            if s.kind == "dagger":  # a learner identified by what it is trained on: the truth and rounds before
                before = [truth[s.task]] + [x.config_hash for x in s.configs[:k - 1]]
                assert c.policy == learner.TRAINED and c.policy_digest == learner.identity(s.task, before)
                assert c.dagger_round == k and c.scene_part[0] == s.config.scene_part[0] + k - 1
            n = s.first_shards  # the shards it starts with; top-ups follow from what they deliver
            assert f"{shard_name(c, 0)}" in printed and f"{shard_name(c, n - 1)}" in printed
    assert len(_planned_shards(printed)) == 2 * sum(len(s.configs) for s in recipe.plan(r))


def test_ground_truth_hashes_did_not_move(tmp_path):
    """Datasets made before slices had worlds of their own still resume: a plain run and a
    recipe that shares scenes between slices hash as they did."""
    path = tmp_path / "shared.toml"
    path.write_text((MANIFESTS / "smoke.toml").read_text() + "shared_scenes = true\n")
    slices = {(s.task, s.kind): s.config.config_hash for s in recipe.plan(recipe.load(path))}
    assert slices[("vln", "gt")] == "0dd2daac8dc758d9a14200f43c56da26f61944c2cf44cbf552ee6ac41677b4f8"
    assert slices[("follow", "gt")] == "4c2c778c339f3f292133695505f208035b2b24d5340c2b37eed54bbf15a5b8b2"
    assert RolloutConfig().config_hash == "15f9ed5e3852ea7de470e839724422bb32cb35ad64446b1b092dbe6d89368aad"


def test_every_slice_and_round_of_the_paper_recipe_has_scenes_of_its_own(capsys):
    slices = recipe.plan(recipe.load(MANIFESTS / "uninavid-3.6m.toml"))
    seen: dict[int, str] = {}
    for s in slices:
        for c in s.configs:  # from the config alone, as the runner picks them
            for seed in {scene_seed(c, i) for i in range(0, s.shards * c.episodes_per_shard, c.episodes_per_scene)}:
                assert seen.setdefault(seed, c.source + c.task) == c.source + c.task
    assert len(seen) >= 7000
    assert cli.main(["rollout", "--recipe", str(MANIFESTS / "uninavid-3.6m.toml"), "--dry-run"]) == 0
    assert f"{len(seen):,d} distinct scenes in all; 0 shared between slices" in capsys.readouterr().out


def test_the_expert_is_refused_as_a_recipes_learner(tmp_path, capsys):
    path = tmp_path / "r.toml"
    path.write_text((MANIFESTS / "smoke.toml").read_text().replace('dagger_policy = "baseline"', 'dagger_policy = "expert"'))
    for argv in (["--recipe", str(path)], ["--recipe", str(MANIFESTS / "smoke.toml"), "--policy", "expert"]):
        assert cli.main(["rollout", *argv, "--dry-run"]) == 2
        err = capsys.readouterr().err
        assert "repeat the ground truth" in err and err.count("\n") == 1


@pytest.mark.parametrize("flag", [["--shards", "3"], ["--episodes-per-shard", "2"], ["--expert", "shortest"],
                                  ["--lowlevel-share", "0.2"]])
def test_flags_that_cannot_apply_beside_a_recipe_are_refused(flag, capsys):
    assert cli.main(["rollout", "--recipe", str(MANIFESTS / "smoke.toml"), "--dry-run", *flag]) == 2
    err = capsys.readouterr().err
    assert flag[0] in err and "beside --recipe" in err and err.count("\n") == 1


def test_ray_executor_writes_the_local_executors_rows(tmp_path):
    pytest.importorskip("ray")
    local, remote = tmp_path / "local", tmp_path / "ray"
    assert rollout(local, "--shards", "2", "--episodes-per-shard", "2", "--workers", "1") == 0
    assert rollout(remote, "--shards", "2", "--episodes-per-shard", "2", "--executor", "ray") == 0
    assert cli.main(["validate", str(remote)]) == 0
    for table in ("samples", "episodes", "instructions"):
        assert read_all(local, table).equals(read_all(remote, table))
    a, b = read_all(local, "frames"), read_all(remote, "frames")
    assert a.drop(["rgb"]).equals(b.drop(["rgb"]))  # poses, actions; pixels too on this one machine:
    assert a.column("rgb").equals(b.column("rgb"))


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    root = tmp_path_factory.mktemp("ex")
    assert rollout(root, "--shards", "1", "--episodes-per-shard", "2", "--workers", "1") == 0
    assert rollout(root, "--task", "eqa", "--shards", "1", "--episodes-per-shard", "1", "--workers", "1") == 0
    out = root / "uninavid"
    assert cli.main(["export", str(root), "--format", "uninavid", "--out", str(out)]) == 0
    return root, out


def test_uninavid_export_reads_back(exported):
    root, out = exported
    with open(out / "uninavid.json") as f:
        records = json.load(f)
    assert isinstance(records, list) and len({r["id"] for r in records}) == len(records)
    samples = {}
    for ep in open_dataset(root).episodes():
        for s in ep.samples:
            samples[s.sample_id] = (ep, s)
    assert len(records) == len(samples)
    checked = 0
    for r in records[::7]:
        sid = Path(r["video"]).stem
        ep, s = samples[sid]
        human, gpt = r["conversations"][0]["value"], r["conversations"][1]["value"]
        if s.kind == "answer":
            assert "NAV_ID" not in r["id"] and human == s.instruction and gpt == s.answer
        else:
            assert r["id"] == f"NAV_ID_{ep.info['task'].upper()}_{s.episode_id}_{s.start_step}_{s.step}"
            assert human == REFERENCE_PROMPT.format(s.instruction)  # byte for byte
            assert gpt.split() == [("stop", "forward", "left", "right")[a] for a in s.actions]
        with av.open(str(out / r["video"])) as c:
            stream = c.streams.video[0]
            frames = [f.to_ndarray(format="rgb24") for f in c.decode(video=0)]
            assert stream.average_rate == 1
        assert len(frames) == s.step - s.start_step + 1
        diff = np.abs(frames[-1].astype(int) - ep.frames[s.step].astype(int)).mean()
        assert diff < 6.0  # the same frame, within codec noise
        checked += 1
    assert checked >= 5


def test_uninavid_export_resumes_and_balances(exported, tmp_path, capsys):
    root, out = exported
    assert cli.main(["export", str(root), "--format", "uninavid", "--out", str(out)]) == 0
    assert "2 kept from before" in capsys.readouterr().out
    bal = tmp_path / "bal"
    assert cli.main(["export", str(root), "--format", "uninavid", "--out", str(bal), "--balance"]) == 0
    records = json.loads((bal / "uninavid.json").read_text())
    firsts = [r["conversations"][1]["value"].split()[0] for r in records if r["id"].startswith("NAV_ID")]
    share = {k: firsts.count(k) / len(firsts) for k in ("forward", "left", "right", "stop")}
    for k, w in {"forward": 3.5, "left": 2, "right": 2, "stop": 1.5}.items():
        assert share[k] == pytest.approx(w / 9, abs=0.02)
    assert len({r["id"] for r in records}) == len(records)


def test_uninavid_dry_run_counts_and_writes_nothing(exported, tmp_path, capsys):
    root, out = exported
    records = json.loads((out / "uninavid.json").read_text())
    dry = tmp_path / "dry"
    assert cli.main(["export", str(root), "--format", "uninavid", "--out", str(dry), "--dry-run"]) == 0
    assert f"{len(records):,d} records" in capsys.readouterr().out and not dry.exists()

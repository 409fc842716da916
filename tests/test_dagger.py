"""DAgger and eval: a learner in the loop, every label the expert's from the learner's state,
a policy server on loopback (good and failing), and the eval harness scoring the expert."""

from __future__ import annotations

import base64
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pyarrow.parquet as pq
import pytest

from datagen import cli
from datagen.config import RolloutConfig
from datagen.episode import SceneContext
from datagen.evaluate import evaluate
from datagen.world import scenegen
from datagen.world.actions import Action, step
from experts.dagger import STUCK_STEPS, Relabeler
from experts.geodesic import RouteFollower, Waypoint
from datagen.store.layout import sample_id
from tests.conftest import rollout
from tests.helpers import LoopbackServer, same_data

DAGGER = ["--width", "64", "--height", "48", "--quiet", "--episodes-per-shard", "2", "--eval-episodes", "0",
          "--max-steps", "120"]


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    root = tmp_path_factory.mktemp("gt")
    assert rollout(root, "--shards", "1", "--episodes-per-shard", "3", "--workers", "1") == 0
    ckpt = root / "base.npz"
    assert cli.main(["train-baseline", str(root), "--out", str(ckpt)]) == 0
    return ckpt


@pytest.fixture(scope="module")
def dagger_run(baseline, tmp_path_factory):
    out = tmp_path_factory.mktemp("dagger")
    assert cli.main(["dagger", "--policy", str(baseline), "--rounds", "2", "--shards", "2", "--out", str(out),
                     *DAGGER]) == 0
    return out


def _shards(root: Path, source: str | None = None) -> list[Path]:
    return [d for d in sorted((root / "shards").iterdir()) if not d.name.startswith(".")
            and (source is None or json.loads((d / "manifest.json").read_text())["source"] == source)]


def test_dagger_rounds_validate_and_record_beta(dagger_run):
    assert cli.main(["validate", str(dagger_run)]) == 0
    for k, beta in ((1, 0.75), (2, 0.5625)):
        shards = _shards(dagger_run, f"dagger-r{k}")
        assert len(shards) == 2
        m = json.loads((shards[0] / "manifest.json").read_text())
        assert m["dagger"]["round"] == k and m["dagger"]["beta"] == pytest.approx(beta)
    rounds = json.loads((dagger_run / "manifest.json").read_text())["dagger"]
    assert [r["round"] for r in rounds] == [1, 2]


def test_every_label_is_the_expert_planned_afresh_from_the_learners_state(dagger_run):
    ctxs, checked, learner_steps = {}, 0, 0
    for shard in _shards(dagger_run):
        episodes = pq.read_table(shard / "episodes.parquet").to_pylist()
        frames = pq.read_table(shard / "frames.parquet", columns=["episode_id", "step", "x", "y", "yaw", "action",
                                                                  "actor", "learner_actions"]).to_pylist()
        labels = {r["sample_id"]: r["actions"] for r in pq.read_table(shard / "samples.parquet").to_pylist()}
        for ep in episodes:
            seed = ep["scene_seed"]
            if seed not in ctxs:
                ctxs[seed] = SceneContext.build(scenegen.generate(seed, max_radius=0.3))
            navmap = ctxs[seed].navmap(ep["radius"])
            goal = json.loads(ep["goal"])
            rows = [f for f in frames if f["episode_id"] == ep["episode_id"]]
            route = RouteFollower(navmap, [Waypoint(x, y, 0.6) for x, y in goal["waypoints"]])
            leg = 0
            for f in rows:
                pose = (f["x"], f["y"], f["yaw"])
                leg = route.leg_after(pose, leg)  # the landmarks passed so far, replayed from the start
                want, p, k = [], pose, leg
                for _ in range(4):
                    a, k = route.act(p, k)
                    want.append(int(a))
                    if a == Action.STOP:
                        break
                    p, _ = step(p, a, navmap)
                want += [0] * (4 - len(want))
                sid = sample_id(ep["episode_id"], "nav", 0, f["step"])
                got = labels[sid]
                assert got == want, (sid, got, want)
                # the executed action is the first of whoever acted
                acted = got[0] if f["actor"] == "expert" else f["learner_actions"][0]
                assert f["action"] == acted
                learner_steps += f["actor"] == "learner"
                checked += 1
    assert checked > 100 and learner_steps > 0


def test_relabeler_takes_over_when_the_learner_is_stuck(navmaps7):
    nm = navmaps7[0.2]
    pts = nm.frame.to_world(*[int(v[0]) for v in np.nonzero(nm.free)])
    rel = Relabeler(nm, [pts], [(pts[0], pts[1], 0.0)])
    pose = (pts[0], pts[1], 0.0)
    flags = [rel.lost(pose) for _ in range(STUCK_STEPS + 2)]
    assert not any(flags[:STUCK_STEPS - 1]) and all(flags[STUCK_STEPS - 1:])


# -- a policy server on loopback --------------------------------------------------------------
class _Server:
    """A real HTTP policy server on loopback; `mode` picks how /act answers."""

    def __init__(self, mode: str = "good"):
        self.mode, self.requests, self.calls = mode, [], 0
        self.loop = LoopbackServer(self._answer)
        self.url = self.loop.base + "/policy"

    def _answer(self, path: str, body: dict):
        self.requests.append((path, body))
        status, answer, headers = 200, {}, {}
        if path.endswith("/act"):
            self.calls += 1
            mode = self.mode
            if mode == "flaky":  # a 429 first, then good answers
                mode = "429" if self.calls == 1 else "good"
            if mode == "good":
                answer = {"actions": ["forward", "left", "forward", "forward"][body["step"] % 2:]}
            elif mode == "slow":
                time.sleep(1.0)
            elif mode == "500":
                status = 500
            elif mode == "429":
                status, headers = 429, {"Retry-After": "0"}
            elif mode == "garbage":
                answer = None
        return status, b"{not json" if answer is None else json.dumps(answer).encode(), headers

    def close(self):
        self.loop.close()


@pytest.fixture
def fast_retries(monkeypatch):
    from datagen.policies import remote

    monkeypatch.setattr(remote, "BACKOFF_S", 0.01)


def test_dagger_through_a_policy_server(tmp_path, fast_retries):
    server = _Server("flaky")
    try:
        out = tmp_path / "d"
        assert cli.main(["dagger", "--policy", server.url, "--shards", "1", "--out", str(out), *DAGGER]) == 0
    finally:
        server.close()
    assert cli.main(["validate", str(out)]) == 0
    m = json.loads((_shards(out)[0] / "manifest.json").read_text())
    assert m["counts"]["episodes"] == 2 and m["counts"]["dropped"]["policy_failed"] == 0  # the 429 was retried
    acts = [b for p, b in server.requests if p == "/policy/act"]
    resets = [b for p, b in server.requests if p == "/policy/reset"]
    assert len(resets) == 2 and {b["episode_id"] for b in acts} == {b["episode_id"] for b in resets}
    img = cv2.imdecode(np.frombuffer(base64.b64decode(acts[0]["image_jpeg_b64"]), np.uint8), cv2.IMREAD_COLOR)
    assert img.shape == (48, 64, 3)
    steps = [b["step"] for b in acts if b["episode_id"] == acts[0]["episode_id"]]
    assert steps[:3] == [0, 0, 1] and steps[2:] == list(range(1, len(steps) - 1))  # step 0 resent after the 429


@pytest.mark.parametrize("mode, message", [("slow", "timed out"), ("500", "HTTP 500"), ("garbage", "non-JSON")])
def test_a_failing_policy_server_drops_episodes_not_shards(tmp_path, fast_retries, mode, message, capsys):
    server = _Server(mode)
    try:
        out = tmp_path / mode
        assert cli.main(["dagger", "--policy", server.url, "--shards", "1", "--out", str(out), "--policy-timeout",
                         "0.3", *DAGGER]) == 0
    finally:
        server.close()
    assert cli.main(["validate", str(out)]) == 0
    m = json.loads((_shards(out)[0] / "manifest.json").read_text())
    assert m["counts"]["episodes"] == 0 and m["counts"]["dropped"]["policy_failed"] == 2
    assert all(message in f for f in m["counts"]["policy_failures"])
    assert "policy_failed" in capsys.readouterr().out


def test_bad_policy_values_are_one_line_errors(tmp_path, capsys):
    for bad in ("nosuchmodule_xyz:make", str(tmp_path / "missing.npz"), "what"):
        assert cli.main(["eval", "--policy", bad, "--episodes", "1", "--quiet"]) == 2
        err = capsys.readouterr().err
        assert err.startswith("datagen: error: --policy") and err.count("\n") == 1


def test_eval_harness_scores_the_expert_as_the_expert(capsys):
    result = evaluate("expert", RolloutConfig(split="val", width=64, height=48), episodes=12)
    assert result["episodes"] >= 10 and result["SR"] >= 0.98 and result["OS"] >= result["SR"]


def test_in_process_policy_factory(tmp_path):
    out = tmp_path / "f"
    assert cli.main(["dagger", "--policy", "tests.test_dagger:always_forward", "--shards", "1", "--out", str(out),
                     *DAGGER]) == 0
    frames = pq.read_table(_shards(out)[0] / "frames.parquet", columns=["actor", "learner_actions"]).to_pylist()
    assert all(f["learner_actions"] == [1, 1, 1, 1] for f in frames)


class _Forward:
    def reset(self, episode):
        pass

    def act(self, frame, instruction):
        assert frame.shape == (48, 64, 3) and instruction
        return [1, 1, 1, 1]

    def close(self):
        pass


def always_forward():
    return _Forward()


def test_objectnav_dagger_and_eval(tmp_path):
    """ObjectNav has a relabeler too: the shortest way to the nearest instance, from the learner's state."""
    from experts.dagger import ObjectRelabeler
    from experts.explorer import APPROACH_M

    result = evaluate("expert", RolloutConfig(task="objectnav", split="val", width=64, height=48), episodes=6)
    assert result["episodes"] >= 5 and result["SR"] >= 0.98
    out = tmp_path / "o"
    assert cli.main(["dagger", "--task", "objectnav", "--policy", "tests.test_dagger:always_forward", "--shards", "1",
                     "--out", str(out), *DAGGER]) == 0
    assert cli.main(["validate", str(out)]) == 0
    shard = _shards(out)[0]
    ep = pq.read_table(shard / "episodes.parquet").to_pylist()[0]
    frames = [f for f in pq.read_table(shard / "frames.parquet").to_pylist() if f["episode_id"] == ep["episode_id"]]
    labels = {r["sample_id"]: r["actions"] for r in pq.read_table(shard / "samples.parquet").to_pylist()}
    ctx = SceneContext.build(scenegen.generate(ep["scene_seed"], max_radius=0.3))
    navmap = ctx.navmap(ep["radius"])
    goal = json.loads(ep["goal"])
    fresh = ObjectRelabeler(navmap, [o for o in ctx.spec.objects if o.id in goal["instances"]], [], APPROACH_M)
    for f in frames:
        assert labels[sample_id(ep["episode_id"], "nav", 0, f["step"])] == fresh.label((f["x"], f["y"], f["yaw"]), 4)


def test_a_killed_training_dagger_run_resumes_to_the_uninterrupted_run(tmp_path):
    """Round 2's learner is the baseline refit on the ground truth and round 1 only: killed
    after a round-2 shard and resumed, the run trains the same learners and makes the same data."""
    gt = tmp_path / "gt"
    assert rollout(gt, "--shards", "1", "--episodes-per-shard", "3", "--workers", "1") == 0
    whole, killed = shutil.copytree(gt, tmp_path / "whole"), shutil.copytree(gt, tmp_path / "killed")
    args = ["dagger", "--policy", "baseline", "--rounds", "2", "--shards", "3", "--workers", "1", *DAGGER]
    assert cli.main([*args, "--out", str(whole)]) == 0
    proc = subprocess.Popen([sys.executable, "-m", "datagen.cli", *args, "--out", str(killed)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None and not _shards(killed, "dagger-r2"):
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert len(_shards(killed, "dagger-r2")) < 3  # it died inside round 2
    assert cli.main([*args, "--out", str(killed), "--resume"]) == 0
    assert {d.name for d in _shards(whole)} == {d.name for d in _shards(killed)}
    assert same_data(whole, killed)
    ckpts = sorted((whole / "policies").glob("*.npz"))
    assert len(ckpts) == 2 and all(np.load(c)["weights"].tobytes() == np.load(killed / "policies" / c.name)["weights"]
                                   .tobytes() for c in ckpts)
    rounds = json.loads((whole / "manifest.json").read_text())["dagger"]
    assert len(rounds[1]["trained_on"]) == 2 and rounds[1]["trained_on"][:1] == rounds[0]["trained_on"]

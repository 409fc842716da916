"""Augmentation and low-level instructions: variants keep their slots (checked here by an
extraction of the test's own), the corpus gets richer, the LLM backend against a fake
OpenAI-compatible server, and low-level instructions that replay to their window's end."""

from __future__ import annotations

import json
import re
import shutil
from collections import Counter
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from datagen import cli
from datagen.episode import SceneContext
from datagen.store.reader import open_dataset
from datagen.world import scenegen
from datagen.world.actions import step
from tests.conftest import rollout
from tests.helpers import LoopbackServer, read_all

TASKS = ("vln", "objectnav", "eqa", "follow")


@pytest.fixture(scope="module")
def all_tasks(tmp_path_factory):
    root = tmp_path_factory.mktemp("all")
    for task in TASKS:
        assert rollout(root, "--task", task, "--shards", "1", "--episodes-per-shard", "6", "--workers", "1") == 0
    return root


def _shards(root: Path):
    return [d for d in sorted((root / "shards").iterdir()) if not d.name.startswith(".")]


def _originals(root: Path) -> dict[str, tuple[str, str]]:
    """episode -> (task, its generated instruction)."""
    out = {}
    for d in _shards(root):
        task = json.loads((d / "manifest.json").read_text())["task"]
        for r in pq.read_table(d / "instructions.parquet").to_pylist():
            if r["source"] == "generated":
                out.setdefault(r["episode_id"], (task, r["text"]))
    return out


def _variants(root: Path, name: str) -> list[dict]:
    rows = []
    for d in _shards(root):
        p = d / "overlays" / name / "instructions.parquet"
        rows += pq.read_table(p).to_pylist() if p.exists() else []
    return rows


# an extraction independent of datagen.language.slots: what a reader checks by hand
_SAME = {"sofa": "couch", "television": "tv", "painting": "picture", "bookshelf": "shelf", "doorway": "door",
         "colour": "color"}
_NUMBERS = {w: i for i, w in enumerate("zero one two three four five six seven eight nine ten eleven twelve thirteen "
                                       "fourteen fifteen sixteen seventeen eighteen nineteen twenty".split())}
_COLORS = set("red orange yellow green blue purple pink brown black white gray beige".split())
_THINGS = set("bed cabinet chair couch fridge lamp picture plant shelf sink table toilet tv rug door".split())


def _mine(text: str) -> tuple:
    words = [_SAME.get(w, w) for w in re.findall(r"[a-z]+(?:-[a-z]+)?|\d+", text.lower())]
    things = Counter((words[i - 1] if i and words[i - 1] in _COLORS else "", w) for i, w in enumerate(words)
                     if w in _THINGS)
    turns = [w for w in words if w in ("left", "right")]
    numbers = [int(w) if w.isdigit() else _NUMBERS[w] for w in words if w.isdigit() or w in _NUMBERS]
    people = Counter(w for w in words if w in ("man", "woman", "shirt", "t-shirt", "pants", "skirt", "dress", "hat",
                                               "bag", "top"))
    rooms = Counter(r for r in ("kitchen", "bedroom", "bathroom", "hallway", "office", "living room", "dining room")
                    for _ in re.finditer(rf"\b{r}\b", " ".join(words)))
    asked = ("color" in words, "room" in words and "what" in words)
    return sorted(things.items()), turns, numbers, sorted(people.items()), sorted(rooms.items()), asked


def test_variants_keep_their_slots_and_enrich_the_corpus(all_tasks, tmp_path):
    root = shutil.copytree(all_tasks, tmp_path / "a")
    assert cli.main(["augment", str(root), "--variants", "3"]) == 0
    assert cli.main(["validate", str(root)]) == 0
    originals = _originals(root)
    variants = _variants(root, "augment-lexicon")
    per_episode = Counter(v["episode_id"] for v in variants)
    full = sum(per_episode[e] == 3 for e in originals) / len(originals)
    assert full >= 0.9
    for e in originals:  # distinct, and none equal to the original
        texts = [v["text"] for v in variants if v["episode_id"] == e]
        assert len(set(texts)) == len(texts) and originals[e][1] not in texts
    assert {originals[e][0] for e in per_episode} == set(TASKS)

    def bigrams(texts):
        out = set()
        for t in texts:
            w = re.findall(r"[a-z]+|\d+", t.lower())
            out |= set(zip(w, w[1:]))
        return out

    base = [t for _, t in originals.values()]
    assert len(bigrams(base + [v["text"] for v in variants])) >= 2 * len(bigrams(base))

    # ~200 variants across tasks (9 asked of each episode, at most a few refused as duplicates),
    # every one checked against its original by the test's own extraction
    assert cli.main(["augment", str(root), "--variants", "9", "--seed", "1"]) == 0
    many = _variants(root, "augment-lexicon")
    assert len(many) >= 0.85 * 9 * len(originals) >= 150
    assert {originals[v["episode_id"]][0] for v in many} == set(TASKS)
    for v in many:
        assert _mine(v["text"]) == _mine(originals[v["episode_id"]][1]), (originals[v["episode_id"]][1], v["text"])


def test_reader_picks_original_one_or_all_variants(all_tasks, tmp_path):
    from datagen.store import open_dataset

    root = shutil.copytree(all_tasks, tmp_path / "r")
    assert cli.main(["augment", str(root), "--variants", "2"]) == 0
    ds = open_dataset(root)
    nav = lambda mode: [s for e in ds.episodes(task="objectnav", instructions=mode) for s in e.samples]  # noqa: E731
    orig, one, both = nav("original"), nav("one"), nav("all")
    assert len(one) == len(orig) and len(both) == 3 * len(orig)
    assert {s.instruction for s in one}.isdisjoint({s.instruction for s in orig})
    assert len({s.sample_id for s in both}) == len(both)


def test_a_damaged_overlay_is_found(all_tasks, tmp_path):
    root = shutil.copytree(all_tasks, tmp_path / "v")
    assert cli.main(["augment", str(root), "--variants", "1"]) == 0
    target = next(root.glob("shards/*/overlays/augment-lexicon/instructions.parquet"))
    data = bytearray(target.read_bytes())
    data[len(data) // 2] ^= 0xFF
    target.write_bytes(bytes(data))
    from datagen.store.validate import validate

    faults = validate(root).faults
    assert any("overlays/augment-lexicon/instructions.parquet" in f.file for f in faults)


# -- the LLM backend against a fake OpenAI-compatible server -------------------------------------
class _FakeLLM:
    """Answers chat completions by the seed: good, slot-losing, malformed; the first call 429."""

    def __init__(self):
        self.calls = 0
        self.loop = LoopbackServer(self._answer)
        self.url = self.loop.base + "/v1"

    def _answer(self, path: str, body: dict):
        self.calls += 1
        assert path == "/v1/chat/completions" and body["model"] == "fake-1"
        assert "rephrase the instruction" in body["messages"][0]["content"]
        text = body["messages"][1]["content"]
        if self.calls == 1:
            return 429, b"{}", {"Retry-After": "0"}
        kind = body["seed"] % 3
        if kind == 0:  # good: a polite rewording, standing in for a model
            return 200, json.dumps({"choices": [{"message": {"content": "Please, " + text[0].lower() + text[1:]}}]}).encode(), {}
        if kind == 1:  # loses its objects
            return 200, json.dumps({"choices": [{"message": {"content": "Go somewhere nice."}}]}).encode(), {}
        return 200, b'{"choices": [', {}


def test_llm_backend_accepts_good_rejects_bad_and_caches(all_tasks, tmp_path, monkeypatch, capsys):
    from datagen.language import llm

    monkeypatch.setattr(llm, "BACKOFF_S", 0.01)
    root = shutil.copytree(all_tasks, tmp_path / "l")
    for d in _shards(root):  # one task is enough here
        if not d.name.startswith("objectnav"):
            shutil.rmtree(d)
    server = _FakeLLM()
    cfg = tmp_path / "llm.json"
    cfg.write_text(json.dumps({"base_url": server.url, "model": "fake-1", "api_key": "x", "concurrency": 2}))
    try:
        args = ["augment", str(root), "--backend", "llm", "--variants", "3", "--llm-config", str(cfg)]
        assert cli.main(args) == 0
        first = server.calls
        m = json.loads(next(root.glob("shards/*/overlays/augment-llm/manifest.json")).read_text())
        rows = _variants(root, "augment-llm")
        assert any(r["source"] == "augmented:llm" for r in rows)  # good ones accepted
        assert m["rejected"].get("lost_objects", 0) > 0 and m["rejected"].get("llm_failed", 0) > 0
        assert all(r["text"] != "Go somewhere nice." for r in rows)
        assert cli.main(args) == 0  # again: every answer (and failure retried) from the cache or re-asked only
        out = capsys.readouterr().out
        assert server.calls - first == m["rejected"]["llm_failed"]  # cached answers make no request; failures are asked again
        assert "LLM requests" in out
    finally:
        server.loop.close()


def test_llm_backend_needs_an_endpoint(all_tasks, monkeypatch, capsys):
    for k in ("DATAGEN_LLM_BASE_URL", "DATAGEN_LLM_MODEL"):
        monkeypatch.delenv(k, raising=False)
    assert cli.main(["augment", str(all_tasks), "--backend", "llm"]) == 2
    assert "DATAGEN_LLM_BASE_URL" in capsys.readouterr().err


# -- low-level instructions ------------------------------------------------------------------------
_WORDS = {w: i for i, w in enumerate("zero one two three four five six seven eight nine ten eleven twelve thirteen "
                                     "fourteen fifteen sixteen seventeen eighteen nineteen".split())}


def _replay_actions(text: str) -> list[int]:
    """The test's own reading of a low-level instruction back into actions."""
    out = []
    for clause in re.split(r",|\.", text.lower()):
        m = re.search(r"(forward|straight|left|right)\D*?(\d+|[a-z]+) (steps?|degrees)", clause)
        if not m:
            continue
        n = int(m.group(2)) if m.group(2).isdigit() else _WORDS[m.group(2)]
        if m.group(3) == "degrees":
            n //= 30
        out += [{"forward": 1, "straight": 1, "left": 2, "right": 3}[m.group(1)]] * n
    return out


def test_lowlevel_instructions_replay_to_the_window_end(all_tasks):
    shard = next(d for d in _shards(all_tasks) if d.name.startswith("vln"))
    episodes = pq.read_table(shard / "episodes.parquet").to_pylist()
    frames = pq.read_table(shard / "frames.parquet", columns=["episode_id", "step", "x", "y", "yaw"]).to_pylist()
    samples = [s for s in pq.read_table(shard / "samples.parquet").to_pylist() if s["kind"] == "lowlevel"]
    windows = {(s["episode_id"], s["start_step"], s["instruction"]): [] for s in samples}
    for s in samples:
        windows[(s["episode_id"], s["start_step"], s["instruction"])].append(s["step"])
    assert len(windows) >= 3
    pose_of = {(f["episode_id"], f["step"]): (f["x"], f["y"], f["yaw"]) for f in frames}
    for (eid, start, text), steps in windows.items():
        ep = next(e for e in episodes if e["episode_id"] == eid)
        navmap = SceneContext.build(scenegen.generate(ep["scene_seed"], max_radius=0.3)).navmap(ep["radius"])
        end = max(steps)
        assert sorted(steps) == list(range(start, end + 1)) and end - start < 20
        pose = pose_of[(eid, start)]
        for a in _replay_actions(text):
            pose, _ = step(pose, a, navmap)
        assert tuple(pose) == pose_of[(eid, end)], text  # exactly: the same arithmetic as the rollout
    nav = sum(1 for s in pq.read_table(shard / "samples.parquet", columns=["kind"]).column("kind").to_pylist()
              if s == "nav")
    assert 0.03 <= len(samples) / nav <= 0.3  # about the paper's 70k per 640k


def test_lowlevel_overlay_cuts_what_the_rollout_cuts_and_len_counts_it(tmp_path):
    """`augment --lowlevel` on a dataset rolled out without low-level samples adds exactly the
    windows a rollout with them makes, and `len(ds)` counts what iteration yields."""
    bare, full = tmp_path / "bare", tmp_path / "full"
    assert rollout(bare, "--shards", "1", "--episodes-per-shard", "3", "--workers", "1", "--lowlevel-share", "0") == 0
    assert rollout(full, "--shards", "1", "--episodes-per-shard", "3", "--workers", "1") == 0
    assert cli.main(["augment", str(bare), "--lowlevel", "--no-variants"]) == 0
    ds = open_dataset(bare)
    got = sorted((s.sample_id, s.instruction, tuple(s.actions)) for s in ds.samples() if s.kind == "lowlevel")
    want = sorted((r["sample_id"], r["instruction"], tuple(r["actions"])) for r in read_all(full, "samples").to_pylist()
                  if r["kind"] == "lowlevel")
    assert got and got == want
    assert len(ds) == sum(1 for _ in ds.samples()) == len(open_dataset(full))

"""`datagen stats` figures against the same figures computed independently from Parquet."""

import collections
import json
import re

import pytest

from datagen import cli, stats
from tests.conftest import rollout
from tests.helpers import read_all


@pytest.fixture(scope="module")
def mixed(reference, tmp_path_factory):
    import shutil

    root = shutil.copytree(reference, tmp_path_factory.mktemp("mixed") / "d")
    assert rollout(root, "--task", "eqa", "--shards", "1", "--episodes-per-shard", "2", "--workers", "1") == 0
    return root


def test_figures_match_an_independent_count(mixed):
    s = stats.compute(mixed)
    samples = read_all(mixed, "samples").to_pylist()
    episodes = {e["episode_id"]: e for e in read_all(mixed, "episodes").to_pylist()}
    assert s["samples"] == len(samples) and s["episodes"] == len(episodes)
    mix = collections.Counter((r["task"], "lowlevel" if r["kind"] == "lowlevel" else episodes[r["episode_id"]]["source"],
                               episodes[r["episode_id"]]["split"]) for r in samples)
    assert {(m["task"], m["source"], m["split"]): m["samples"] for m in s["mix"]} == dict(mix)
    for task in ("vln", "eqa"):
        rows = [r for r in samples if r["task"] == task]
        t = s["tasks"][task]
        assert t["samples"] == len(rows)
        assert t["video_mean"] == pytest.approx(sum(r["step"] - r["start_step"] + 1 for r in rows) / len(rows))
        labels = collections.Counter(a for r in rows if r["actions"] is not None for a in r["actions"])
        assert t["labels"] == {"stop": labels[0], "forward": labels[1], "left": labels[2], "right": labels[3]}
        firsts = collections.Counter(r["actions"][0] for r in rows if r["actions"] is not None)
        assert t["first_label"]["forward"] == firsts[1]
        eps = [e for e in episodes.values() if e["task"] == task]
        assert t["expert"]["SR"] == pytest.approx(sum(e["success"] for e in eps) / len(eps))
        assert t["expert"]["SPL"] == pytest.approx(sum(e["spl"] for e in eps) / len(eps))
    texts = [r["text"] for r in read_all(mixed, "instructions").to_pylist() if r["source"] == "generated"]
    vocab = {w for t in texts for w in re.findall(r"[a-z]+", t.lower())}
    assert s["language"]["original"]["vocabulary"] == len(vocab)
    bigrams = {tuple(ws[k:k + 2]) for ws in (re.findall(r"[a-z]+", t.lower()) for t in texts) for k in range(len(ws) - 1)}
    assert s["language"]["original"]["distinct_2grams"] == len(bigrams)
    assert s["scenes"] == len({e["scene_seed"] for e in episodes.values()})


def test_cli_writes_table_plots_json_and_report(mixed, tmp_path, capsys):
    plots = tmp_path / "plots"
    assert cli.main(["stats", str(mixed), "--plots", str(plots), "--json", str(tmp_path / "s.json"),
                     "--markdown", str(plots / "report.md")]) == 0
    out = capsys.readouterr().out
    assert "vln" in out and "eqa" in out and "NaVid" in out
    assert {p.name for p in plots.glob("*.png")} == {"sample_mix.png", "video_length.png", "action_balance.png",
                                                     "top_words.png"}
    assert json.loads((tmp_path / "s.json").read_text())["samples"] > 0
    assert "![action_balance](action_balance.png)" in (plots / "report.md").read_text()

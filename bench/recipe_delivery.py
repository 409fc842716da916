"""The recipe as delivered: run `manifests/uninavid-3.6m.toml` (all tasks) at a scale, then
check from the stored data alone what issue 17 asks:

1. every slice's stored samples against its scaled target (the run prints the table too);
2. no scene shared between two slices (episodes.parquet: scene seed by task and source);
3. DAgger: the share of DAgger frames whose JPEG bytes equal a ground-truth frame's, and per
   round the learner's share of executed steps against 1 - beta and the states more than
   1 m off the expert's route;
4. the baseline's training memory: peak traced allocations of fitting it on a quarter of
   the training shards and on all of them (the normal equations do not grow with the data,
   so the peak is one episode's frames and features: the full-scale figure is the same).

Usage: python bench/recipe_delivery.py [--scale 0.01] [--workers 2] [--out DIR]
"""

from __future__ import annotations

import argparse
import collections
import hashlib
import json
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from datagen import cli, recipe  # noqa: E402
from datagen.policies.baseline import ACCURACY_SAMPLES, fit  # noqa: E402
from datagen.store.reader import open_dataset  # noqa: E402
from tests.helpers import read_all  # noqa: E402

MANIFEST = Path(__file__).resolve().parents[1] / "manifests" / "uninavid-3.6m.toml"


def train_peak_mb(ds, shards) -> float:
    tracemalloc.start()
    fit(ep for s in shards for ep in ds.shard_episodes(s, ("nav",)))
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    return peak


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scale", type=float, default=0.01)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    out = args.out or Path(tempfile.mkdtemp()) / "mix"
    t0 = time.perf_counter()
    assert cli.main(["rollout", "--recipe", str(MANIFEST), "--task", "all", "--scale", str(args.scale), "--out",
                     str(out), "--quiet", "--workers", str(args.workers)] + (["--resume"] if args.out else [])) == 0
    print(f"rollout of the whole mix at scale {args.scale}: {time.perf_counter() - t0:.0f} s into {out}")
    rows = json.loads((out / "manifest.json").read_text())["delivered"]
    worst = max(abs(r["diff"]) for r in rows)
    print(f"1. every slice within {worst:.1%} of its target (target: 2%)")
    targets = recipe.load(MANIFEST).targets
    for r in rows:
        if "answer" in r["kinds"]:
            want = {k: round(targets[f"{r['task']}_{k}_samples"] * args.scale) for k in ("answer", "nav")}
            print(f"   {r['task']}: " + ", ".join(f"{k} {r['kinds'][k]:,d} of {want[k]:,d} "
                                                 f"({r['kinds'][k] / want[k] - 1:+.1%})" for k in want))
    eps = read_all(out, "episodes").select(["task", "source", "scene_seed"]).to_pylist()
    owners = collections.defaultdict(set)
    for e in eps:
        owners[e["scene_seed"]].add((e["task"], e["source"]))
    shared = sum(1 for v in owners.values() if len(v) > 1)
    print(f"2. {len(owners):,d} distinct scenes over {len({(e['task'], e['source']) for e in eps})} slices; "
          f"shared between slices: {shared}")
    ds = open_dataset(out)
    gt = {hashlib.sha1(b).digest() for s in ds.shards(task="vln", source="gt")
          for b in ds.shard_column(s, "frames", "rgb").to_pylist()}
    dagger = [s for s in ds.shards(task="vln") if s.manifest.source.startswith("dagger")]
    frames = [b for s in dagger for b in ds.shard_column(s, "frames", "rgb").to_pylist()]
    same = sum(hashlib.sha1(b).digest() in gt for b in frames)
    print(f"3. DAgger frames equal to a ground-truth frame: {same:,d} of {len(frames):,d} "
          f"({same / max(len(frames), 1):.1%}; target under 20%)")
    for r in json.loads((out / "manifest.json").read_text()).get("dagger", []):
        print(f"   round {r['round']}: learner {r['learner_share']:.1%} of {r['steps']:,d} steps "
              f"(1 - beta = {1 - r['beta']:.1%}), off the route by > 1 m: {r['off_route_share']:.1%}")
    train = [s for s in ds.shards(task="vln") if s.manifest.source == "gt"] + dagger
    quarter = train[:max(1, len(train) // 4)]
    a, b = train_peak_mb(ds, quarter), train_peak_mb(ds, train)
    n = sum(s.manifest.counts["samples"] for s in train)
    print(f"4. baseline training peak (traced): {a:.0f} MB on {len(quarter)} shards, {b:.0f} MB on all {len(train)} "
          f"({n:,d} samples). The normal equations are a fixed 453 x 453, the accuracy check keeps the first "
          f"{ACCURACY_SAMPLES:,d} samples and one episode is decoded at a time, so beyond {ACCURACY_SAMPLES:,d} "
          f"samples the peak stops growing: at full scale about {b:.0f} MB (target under 4 GB)")


if __name__ == "__main__":
    main()

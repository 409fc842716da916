"""`datagen stats` on a synthetic 3.6M-sample dataset (samples, episodes and instructions
tables only, no frames), against pyarrow merely reading the columns stats needs.

Usage: python bench/stats.py [--samples 3600000] [--shards 36]
"""

from __future__ import annotations

import argparse
import json
import resource
import tempfile
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from datagen import stats
from datagen.store import layout
from datagen.store.parquet_sink import write_table

TASKS = ("vln", "objectnav", "eqa", "follow")
WORDS = ("walk", "past", "the", "blue", "couch", "into", "kitchen", "turn", "left", "right", "stop", "near", "red",
         "chair", "bed", "table", "hallway", "bedroom", "search", "for", "a", "plant", "follow", "man", "in")


def synthesize(root: Path, n_samples: int, n_shards: int, per_episode: int = 80) -> None:
    rng = np.random.default_rng(0)
    per_shard = n_samples // n_shards
    for k in range(n_shards):
        task = TASKS[k % len(TASKS)]
        name = layout.ShardName(task, "gt", "train", "0" * 8, k)
        d = layout.shard_dir(root, name)
        d.mkdir(parents=True)
        n_ep = per_shard // per_episode
        eids = [f"{task}-gt-train-s0-{k:03d}{e:05d}" for e in range(n_ep)]
        steps = np.tile(np.arange(per_episode, dtype=np.int32), n_ep)
        ep_of = np.repeat(np.arange(n_ep), per_episode)
        actions = rng.choice(4, size=(len(steps), 4), p=[0.1, 0.5, 0.2, 0.2]).astype(np.int8)
        texts = [" ".join(rng.choice(WORDS, size=int(rng.integers(5, 30)))) for _ in range(n_ep)]
        write_table(d / "samples.parquet", "samples", {
            "sample_id": [f"{eids[e]}-nav-0-{t}" for e, t in zip(ep_of, steps)], "episode_id": [eids[e] for e in ep_of],
            "task": [task] * len(steps), "kind": ["nav"] * len(steps), "start_step": np.zeros(len(steps), np.int32),
            "step": steps, "instruction_id": [f"{eids[e]}-gen" for e in ep_of],
            "instruction": [texts[e] for e in ep_of], "actions": pa.FixedSizeListArray.from_arrays(actions.ravel(), 4),
            "answer": [None] * len(steps)})
        write_table(d / "episodes.parquet", "episodes", {
            "episode_id": eids, "task": [task] * n_ep, "source": ["gt"] * n_ep, "split": ["train"] * n_ep,
            "episode_index": np.arange(n_ep), "scene_seed": rng.integers(0, 1000, n_ep), "instruction": texts,
            "goal": ["{}"] * n_ep, "num_frames": np.full(n_ep, per_episode, np.int32), "success": np.ones(n_ep, bool),
            "spl": rng.uniform(0.8, 1, n_ep), "path_length": rng.uniform(5, 15, n_ep),
            "geodesic_distance": rng.uniform(4, 12, n_ep), "camera_height": np.ones(n_ep), "radius": np.full(n_ep, 0.2),
            "hfov_deg": np.full(n_ep, 90.0), "width": np.full(n_ep, 224, np.int32),
            "height": np.full(n_ep, 224, np.int32), "fx": np.ones(n_ep), "fy": np.ones(n_ep), "cx": np.ones(n_ep),
            "cy": np.ones(n_ep), "expert": ["x"] * n_ep, "metrics": ["{}"] * n_ep})
        write_table(d / "instructions.parquet", "instructions", {
            "episode_id": eids, "instruction_id": [f"{e}-gen" for e in eids], "source": ["generated"] * n_ep,
            "style": ["r2r"] * n_ep, "text": texts})
        write_table(d / "frames.parquet", "frames", {c: [] for c in ("episode_id", "step", "rgb", "x", "y", "yaw",
                                                                      "action")})
        (d / "manifest.json").write_text(json.dumps({"shard": str(name), "task": task, "source": "gt", "split": "train",
                                                     "counts": {"samples": len(steps), "episodes": n_ep}}))


def read_needed(root: Path) -> float:
    t = time.perf_counter()
    for d in sorted((root / "shards").iterdir()):
        pq.read_table(d / "samples.parquet", columns=["kind", "task", "start_step", "step", "actions"])
        pq.read_table(d / "episodes.parquet", columns=["episode_id", "task", "source", "split", "scene_seed",
                                                       "num_frames", "success", "spl", "path_length",
                                                       "geodesic_distance", "metrics"])
        pq.read_table(d / "instructions.parquet", columns=["episode_id", "source", "style", "text"])
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=3_600_000)
    ap.add_argument("--shards", type=int, default=36)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        t = time.perf_counter()
        synthesize(root, args.samples, args.shards)
        print(f"synthesized {args.samples} samples in {args.shards} shards ({time.perf_counter() - t:.0f} s)")
        t_read = min(read_needed(root), read_needed(root))
        t = time.perf_counter()
        s = stats.compute(root)
        t_stats = time.perf_counter() - t
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"pyarrow reading the needed columns: {t_read:.2f} s; datagen stats: {t_stats:.2f} s "
          f"({s['samples']} samples)")
    print(f"stats / read = {t_stats / t_read:.1f}   (target <= 10)   peak RSS {rss:.0f} MB")


if __name__ == "__main__":
    main()

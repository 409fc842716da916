"""`datagen export --format uninavid`: the official Uni-NaVid / NaVid trainer format.

A JSON list of {"id", "video", "conversations"} records, one H.264 mp4 (fps 1) per sample
holding its frames S..T, the prompt byte-identical to Uni-NaVid's evaluation prompt, the
label as four lowercase tokens. EQA answer samples become video-QA records (no `NAV_ID`
in the id, the question as the prompt). Written per shard (`parts/<shard>.json`, last,
after the shard's videos) so an interrupted export resumes where it stopped; the merged
list is `<out>/uninavid.json`. The export grows as the square of episode length (every
sample carries its whole history): `--dry-run` says how big first.
"""

from __future__ import annotations

import json
import os
import zlib
from collections import Counter
from pathlib import Path

import av
import numpy as np
import pyarrow.parquet as pq

from datagen.errors import ConfigError, StoreError
from datagen.store import layout, overlay
from datagen.store.reader import open_dataset
from datagen.store.sha import write_json_atomic
from datagen.store.labels import TOKENS

PROMPT = ("Imagine you are a robot programmed for navigation tasks. You have been given a video of historical "
          "observations and an image of the current observation <image>. Your assigned task is: '{instruction}'. "
          "Analyze this series of images to determine your next four actions. The predicted action should be one "
          "of the following: forward, left, right, or stop.")
BALANCE = {"forward": 3.5, "left": 2.0, "right": 2.0, "stop": 1.5}  # NaVid's first-action mix
MERGED = "uninavid.json"


def record(task: str, episode_id: str, kind: str, start: int, step: int, instruction: str, actions, answer,
           video: str) -> dict:
    if kind == "answer":
        return {"id": f"{task.upper()}_{episode_id}_{start}_{step}_answer", "video": video,
                "conversations": [{"from": "human", "value": instruction}, {"from": "gpt", "value": answer}]}
    return {"id": f"NAV_ID_{task.upper()}_{episode_id}_{start}_{step}", "video": video,
            "conversations": [{"from": "human", "value": PROMPT.format(instruction=instruction)},
                              {"from": "gpt", "value": " ".join(TOKENS[a] for a in actions)}]}


def _write_mp4(path: Path, frames: np.ndarray) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp.mp4")
    with av.open(str(tmp), "w") as container:
        stream = container.add_stream("libx264", rate=1)
        stream.width, stream.height, stream.pix_fmt = frames.shape[2], frames.shape[1], "yuv420p"
        stream.options = {"crf": "18"}
        for img in frames:
            for packet in stream.encode(av.VideoFrame.from_ndarray(img, format="rgb24")):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)
    os.replace(tmp, path)


def export(root: Path, out: Path, instructions: str = "original", balance: bool = False, dry_run: bool = False,
           say=print, progress=None) -> dict:
    """Write (or with `dry_run`, count) the trainer's records; `progress(shard)` after each shard."""
    if instructions not in ("original", "augmented"):
        raise ConfigError(f"--instructions {instructions!r}: choose original or augmented")
    mode = "one" if instructions == "augmented" else "original"
    ds = open_dataset(root)
    out = Path(out)
    parts = out / "parts"
    totals = Counter()
    if dry_run:  # from the samples' windows alone: nothing decoded
        for shard in ds.shards():
            if progress:
                progress(shard.name)
            eps = pq.read_table(shard.path / layout.table_file("episodes"), columns=["width", "height"]).to_pylist()
            per = (eps[0]["width"] * eps[0]["height"] * 3 / 40) if eps else 0.0  # H.264 at crf 18: ~40x under raw
            tables = [pq.read_table(shard.path / layout.table_file("samples"), columns=["start_step", "step"])]
            tables += [t for o in overlay.names(shard.path)
                       if (t := overlay.read(shard.path, o, "samples", ["start_step", "step"])) is not None]
            for t in tables:
                lengths = np.asarray(t.column("step")) - np.asarray(t.column("start_step")) + 1
                totals["records"] += len(lengths)
                totals["frames"] += int(lengths.sum())
                totals["bytes"] += int(per * lengths.sum())
        say(f"{root}: {totals['records']:,d} records, {totals['frames']:,d} video frames, "
            f"about {totals['bytes'] / 1e6:,.1f} MB of mp4 (before --balance duplicates)")
        return dict(totals)
    parts.mkdir(parents=True, exist_ok=True)
    for shard in ds.shards():
        part = parts / f"{shard.name}.json"
        if progress:
            progress(shard.name)
        if part.exists():  # finished by an earlier run
            totals["shards_kept"] += 1
            continue
        videos = out / "videos" / shard.name
        videos.mkdir(parents=True, exist_ok=True)
        task = shard.manifest.task
        records = []
        for ep in ds.shard_episodes(shard, None, mode):
            for s in ep.samples:
                rel = f"videos/{shard.name}/{s.sample_id}.mp4"
                _write_mp4(out / rel, s.video)
                records.append(record(task, s.episode_id, s.kind, s.start_step, s.step, s.instruction, s.actions,
                                      s.answer, rel))
        write_json_atomic(part, records)
        totals["shards_written"] += 1
    merged = []
    for part in sorted(parts.glob("*.json")):
        try:
            merged += json.loads(part.read_text())
        except ValueError:
            raise StoreError(f"{part} is not valid JSON; delete it and export again") from None
    if balance:
        merged = balanced(merged)
    ids = [r["id"] for r in merged]
    if not balance and len(set(ids)) != len(ids):
        raise StoreError(f"{out}: duplicate record ids; export into an empty --out")
    write_json_atomic(out / MERGED, merged)
    totals["records"] = len(merged)
    say(f"wrote {out / MERGED}: {len(merged):,d} records ({totals['shards_written']} shards exported, "
        f"{totals['shards_kept']} kept from before)")
    return dict(totals)


def _first(r: dict) -> str | None:
    if not r["id"].startswith("NAV_ID_"):
        return None
    return r["conversations"][1]["value"].split()[0]


def balanced(records: list[dict]) -> list[dict]:
    """Duplicate navigation records toward forward:left:right:stop = 3.5:2:2:1.5 by first
    action (none dropped); duplicates get ids with a `_dup<k>` suffix, chosen evenly."""
    by: dict[str, list[dict]] = {k: [] for k in BALANCE}
    for r in records:
        k = _first(r)
        if k in by:
            by[k].append(r)
    total_w = sum(BALANCE.values())
    scale = max(len(by[k]) / (w / total_w) for k, w in BALANCE.items() if by[k])
    out = list(records)
    for k, w in BALANCE.items():
        have = by[k]
        want = int(round(scale * w / total_w))
        if not have:
            continue
        order = sorted(have, key=lambda r: zlib.crc32(r["id"].encode()))
        for n in range(max(want - len(have), 0)):
            src = order[n % len(order)]
            out.append(src | {"id": f"{src['id']}_dup{n // len(order) + 1}"})
    return out

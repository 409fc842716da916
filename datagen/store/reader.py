"""The dataset reader for training: iterate episodes (each episode's frames decoded once, all
its samples yielded with their video), fetch one sample by id, filter by task/split/source.

    ds = open_dataset("data")
    for episode in ds.episodes(task="vln"):
        for sample in episode.samples:
            sample.video        # uint8 (T - S + 1, H, W, 3), a view into the decoded episode
            sample.actions      # [a_T, a_T+1, a_T+2, a_T+3] or None for an answer sample

Only the columns a call needs are read, and frames come one row group (one episode) at a
time, so memory holds one episode of pixels. Damaged files raise `StoreError` naming them.
"""

from __future__ import annotations

import json
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from datagen.errors import StoreError
from datagen.store import layout, overlay
from datagen.store.jpeg import decode_jpeg
from datagen.store.manifest import ShardManifest, finished_shards

SAMPLE_COLUMNS = ["sample_id", "episode_id", "kind", "start_step", "step", "instruction_id", "instruction",
                  "actions", "answer"]


@dataclass
class Sample:
    sample_id: str
    episode_id: str
    kind: str
    start_step: int
    step: int
    instruction_id: str
    instruction: str
    actions: list[int] | None
    answer: str | None
    video: np.ndarray  # (step - start_step + 1, H, W, 3) uint8


@dataclass
class Episode:
    info: dict  # the episodes.parquet row
    frames: np.ndarray  # (num_frames, H, W, 3) uint8, decoded once
    samples: list[Sample]

    @property
    def episode_id(self) -> str:
        return self.info["episode_id"]


@dataclass(frozen=True)
class Shard:
    path: Path
    manifest: ShardManifest

    @property
    def name(self) -> str:
        return self.path.name


def _read(path: Path, columns=None, filters=None) -> pa.Table:
    try:
        return pq.read_table(path, columns=columns, filters=filters)
    except (OSError, pa.ArrowException) as e:
        raise StoreError(f"{path}: cannot be read ({str(e).splitlines()[0]}); run `datagen validate`") from None


class Dataset:
    """A dataset root: every finished shard (one with a manifest) under `root/shards`."""

    def __init__(self, root: str | Path):
        self.root = Path(root)
        self._shards = [Shard(path, m) for path, m in finished_shards(self.root)]
        self._index: dict[str, tuple[Shard, int]] | None = None

    def shards(self, task: str | None = None, split: str | None = None, source: str | None = None) -> list[Shard]:
        return [s for s in self._shards if (task is None or s.manifest.task == task)
                and (split is None or s.manifest.split == split)
                and (source is None or s.manifest.source == source)]

    def __len__(self) -> int:
        """The samples iteration yields by default: the shards' and their overlays' (low-level)."""
        return sum(s.manifest.counts["samples"] + sum(overlay.rows(s.path, o, "samples") for o in overlay.names(s.path))
                   for s in self._shards)

    @property
    def num_episodes(self) -> int:
        return sum(s.manifest.counts["episodes"] for s in self._shards)

    # -- iteration ---------------------------------------------------------------------------
    def episodes(self, task: str | None = None, split: str | None = None, source: str | None = None,
                 kinds: tuple[str, ...] | None = None, instructions: str = "original") -> Iterator[Episode]:
        """Every episode with its decoded frames and its samples (optionally of some kinds).

        Overlays are read too: low-level samples join the rest; `instructions` picks the
        text of nav samples: "original", "one" (one augmented variant per episode, where
        it has any) or "all" (the original and one more sample per variant)."""
        if instructions not in ("original", "one", "all"):
            raise StoreError(f"instructions={instructions!r}: choose original, one or all")
        for shard in self.shards(task, split, source):
            yield from self._shard_episodes(shard, kinds, instructions)

    def shard_episodes(self, shard: Shard, kinds: tuple[str, ...] | None = None,
                       instructions: str = "original") -> Iterator[Episode]:
        """The episodes of one shard (exports work shard by shard)."""
        return self._shard_episodes(shard, kinds, instructions)

    def shard_column(self, shard: Shard, table: str, column: str) -> pa.ChunkedArray:
        """One column of one of a shard's tables (no pixels decoded)."""
        return _read(shard.path / layout.table_file(table), [column]).column(column)

    def shard_metrics(self, shard: Shard) -> list[dict]:
        """Each episode's metrics (the task's figures: steps, SPL, who drove, ...) without frames."""
        col = _read(shard.path / layout.table_file("episodes"), ["metrics"]).column("metrics").to_pylist()
        return [json.loads(m) for m in col]

    def samples(self, **filters) -> Iterator[Sample]:
        for episode in self.episodes(**filters):
            yield from episode.samples

    def _shard_episodes(self, shard: Shard, kinds, instructions: str = "original") -> Iterator[Episode]:
        episodes = _read(shard.path / layout.table_file("episodes")).to_pylist()
        rows = _read(shard.path / layout.table_file("samples"), SAMPLE_COLUMNS).to_pylist()
        variants: dict[str, list[dict]] = {}
        for name in overlay.names(shard.path):
            extra = overlay.read(shard.path, name, "samples", SAMPLE_COLUMNS)
            rows += extra.to_pylist() if extra is not None else []
            texts = overlay.read(shard.path, name, "instructions")
            for r in texts.to_pylist() if texts is not None else []:
                if r["source"].startswith("augmented:"):
                    variants.setdefault(r["episode_id"], []).append(r)
        by_episode: dict[str, list[dict]] = {}
        for row in rows:
            if kinds is None or row["kind"] in kinds:
                by_episode.setdefault(row["episode_id"], []).extend(_with_variants(row, variants, instructions))
        frames_file = self._frames_file(shard)
        for k, info in enumerate(episodes):
            frames = self._episode_frames(shard, frames_file, k, info)
            yield Episode(info, frames, [self._sample(r, frames) for r in by_episode.get(info["episode_id"], [])])

    def _frames_file(self, shard: Shard) -> pq.ParquetFile:
        path = shard.path / layout.table_file("frames")
        try:
            return pq.ParquetFile(path)
        except (OSError, pa.ArrowException) as e:
            raise StoreError(f"{path}: cannot be read ({str(e).splitlines()[0]}); run `datagen validate`") from None

    def _episode_frames(self, shard: Shard, frames_file: pq.ParquetFile, k: int, info: dict) -> np.ndarray:
        where = shard.path / layout.table_file("frames")
        try:
            group = frames_file.read_row_group(k, columns=["episode_id", "step", "rgb"])
        except (OSError, pa.ArrowException, IndexError) as e:
            raise StoreError(f"{where}: row group {k} cannot be read ({str(e).splitlines()[0]})") from None
        ids = group.column("episode_id")
        steps = group.column("step").to_pylist()
        if len(ids) != info["num_frames"] or (len(ids) and ids[0].as_py() != info["episode_id"]) or \
                steps != list(range(info["num_frames"])):
            raise StoreError(f"{where}: row group {k} does not hold the {info['num_frames']} frames of "
                             f"{info['episode_id']}; run `datagen validate`")
        blobs = group.column("rgb")
        first = decode_jpeg(blobs[0].as_py(), str(where))
        frames = np.empty((len(blobs), *first.shape), np.uint8)
        frames[0] = first
        for k in range(1, len(blobs)):
            decode_jpeg(blobs[k].as_py(), str(where), frames[k])
        return frames

    @staticmethod
    def _sample(row: dict, frames: np.ndarray) -> Sample:
        s, t = row["start_step"], row["step"]
        return Sample(row["sample_id"], row["episode_id"], row["kind"], s, t, row["instruction_id"],
                      row["instruction"], row["actions"], row["answer"], frames[s:t + 1])

    # -- random access -------------------------------------------------------------------------
    def _episode_index(self) -> dict[str, tuple[Shard, int]]:
        if self._index is None:
            self._index = {}
            for shard in self._shards:
                ids = _read(shard.path / layout.table_file("episodes"), ["episode_id"]).column("episode_id")
                for k, eid in enumerate(ids.to_pylist()):
                    self._index[eid] = (shard, k)
        return self._index

    def episode(self, episode_id: str) -> Episode:
        if episode_id not in self._episode_index():
            raise StoreError(f"no episode {episode_id!r} in {self.root}")
        shard, k = self._episode_index()[episode_id]
        info = _read(shard.path / layout.table_file("episodes"), filters=[("episode_id", "=", episode_id)]).to_pylist()[0]
        frames = self._episode_frames(shard, self._frames_file(shard), k, info)
        rows = _read(shard.path / layout.table_file("samples"), SAMPLE_COLUMNS,
                     filters=[("episode_id", "=", episode_id)]).to_pylist()
        return Episode(info, frames, [self._sample(r, frames) for r in rows])

    def sample(self, sample_id: str) -> Sample:
        """One sample by id (its episode's frames are decoded to build its video)."""
        parts = sample_id.rsplit("-", 3)
        episode_id = parts[0] if len(parts) == 4 else ""
        for eid in (episode_id, sample_id.rsplit("-", 4)[0]):  # ids may carry an instruction variant
            if eid in self._episode_index():
                for s in self.episode(eid).samples:
                    if s.sample_id == sample_id:
                        return s
        raise StoreError(f"no sample {sample_id!r} in {self.root}")


def _with_variants(row: dict, variants: dict[str, list[dict]], mode: str) -> list[dict]:
    """A nav sample as the chosen instructions make it: itself, one variant, or both and all."""
    vs = variants.get(row["episode_id"]) if row["kind"] == "nav" else None
    if not vs or mode == "original":
        return [row]

    def as_variant(v: dict) -> dict:
        tag = v["instruction_id"].rsplit("-", 1)[-1]
        return row | {"sample_id": f"{row['sample_id']}-{tag}", "instruction_id": v["instruction_id"],
                      "instruction": v["text"]}

    if mode == "one":
        return [as_variant(vs[zlib.crc32(row["episode_id"].encode()) % len(vs)])]
    return [row] + [as_variant(v) for v in vs]


def open_dataset(root: str | Path = "data") -> Dataset:
    return Dataset(root)

"""The on-disk layout in one place: every path and file name of a dataset is built here.

    OUT/manifest.json                                   the dataset manifest
    OUT/.datagen.lock                                   held by the run writing OUT
    OUT/shards/<task>-<source>-<split>-<cfg8>-<NNNNN>/  one shard
        episodes.parquet frames.parquet samples.parquet instructions.parquet [episodes.mcap]
        manifest.json                                   written last: without it the shard does not exist
    OUT/shards/.tmp-<shard>-<pid>/                      a shard being written
    OUT/shards/<shard>/overlays/<name>/                 an overlay: added rows for a finished shard
        instructions.parquet [samples.parquet]          (augmented variants, low-level samples)
        manifest.json                                   written last; records the shard manifest's sha256
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

SCHEMA_VERSION = 1
SHARDS_DIR = "shards"
DATASET_MANIFEST = "manifest.json"
SHARD_MANIFEST = "manifest.json"
LOCK_FILE = ".datagen.lock"
TMP_PREFIX = ".tmp-"
TABLES = ("episodes", "frames", "samples", "instructions")
MCAP_FILE = "episodes.mcap"
SHARD_RE = re.compile(r"^(?P<task>[a-z]+)-(?P<source>[a-z0-9-]+?)-(?P<split>train|val|test)-(?P<cfg8>[0-9a-f]{8})-(?P<index>\d{5})$")


OVERLAYS_DIR = "overlays"
OVERLAY_MANIFEST = "manifest.json"


def overlays_dir(shard: Path) -> Path:
    return Path(shard) / OVERLAYS_DIR


def table_file(table: str) -> str:
    return f"{table}.parquet"


@dataclass(frozen=True)
class ShardName:
    task: str
    source: str
    split: str
    config_hash: str
    index: int

    def __str__(self) -> str:
        return f"{self.task}-{self.source}-{self.split}-{self.config_hash[:8]}-{self.index:05d}"

    @classmethod
    def parse(cls, name: str) -> "ShardName | None":
        m = SHARD_RE.match(name)
        if not m:
            return None
        return cls(m["task"], m["source"], m["split"], m["cfg8"], int(m["index"]))


def shards_dir(root: Path) -> Path:
    return Path(root) / SHARDS_DIR


def shard_dir(root: Path, name: ShardName | str) -> Path:
    return shards_dir(root) / str(name)


def tmp_shard_dir(root: Path, name: ShardName | str, pid: int) -> Path:
    return shards_dir(root) / f"{TMP_PREFIX}{name}-{pid}"


def dataset_manifest(root: Path) -> Path:
    return Path(root) / DATASET_MANIFEST


def lock_file(root: Path) -> Path:
    return Path(root) / LOCK_FILE


def episode_id(task: str, source: str, split: str, seed: int, index: int) -> str:
    return f"{task}-{source}-{split}-s{seed}-{index:07d}"


def sample_id(episode: str, kind: str, start: int, step: int, variant: str | None = None) -> str:
    base = f"{episode}-{kind}-{start}-{step}"
    return f"{base}-{variant}" if variant else base

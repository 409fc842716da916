"""The manifests of the data contract as typed records: a shard's (written last, so a shard
without a valid one does not exist) and the dataset's (every run, every shard).

Both check their schema version on read. `finished_shards(root)` is the one answer to
"which shards does this dataset hold", used by the reader, validate, augment and the runner.
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

from datagen.errors import StoreError
from datagen.store import layout
from datagen.store.sha import file_sha256, write_json_atomic


@dataclass(frozen=True)
class ShardManifest:
    shard: str
    config_hash: str
    config: dict
    task: str
    source: str
    split: str
    shard_index: int
    episodes_range: tuple[int, int]
    seed: int
    renderer: dict
    counts: dict = field(default_factory=dict)  # episodes, frames, samples, instructions, dropped, scenes, ...
    files: dict = field(default_factory=dict)  # file name -> {bytes, sha256[, rows]}
    schema_version: int = layout.SCHEMA_VERSION
    schema_sha256: str = ""
    dagger: dict | None = None  # round, beta, beta_p, policy, policy_digest

    def to_dict(self) -> dict:
        """The JSON layout on disk."""
        d = {"config_hash": self.config_hash, "config": self.config, "task": self.task, "source": self.source,
             "split": self.split, "shard_index": self.shard_index, "episodes_range": list(self.episodes_range),
             "seed": self.seed, "renderer": self.renderer}
        if self.dagger is not None:
            d["dagger"] = self.dagger
        return d | {"shard": self.shard, "schema_version": self.schema_version, "schema_sha256": self.schema_sha256,
                    "counts": self.counts, "files": self.files}

    @classmethod
    def from_dict(cls, d, where: str = "shard manifest") -> "ShardManifest":
        if not isinstance(d, dict):
            raise StoreError(f"{where}: not a JSON object")
        if d.get("schema_version") != layout.SCHEMA_VERSION:
            raise StoreError(f"{where}: schema version {d.get('schema_version')!r}, this datagen reads "
                             f"{layout.SCHEMA_VERSION}")
        names = {f.name for f in dataclasses.fields(cls)}
        try:
            m = cls(**{k: v for k, v in d.items() if k in names})
            m = dataclasses.replace(m, episodes_range=tuple(m.episodes_range))
        except TypeError as e:
            raise StoreError(f"{where}: missing fields ({e})") from None
        if not isinstance(m.counts, dict) or not isinstance(m.files, dict) or len(m.episodes_range) != 2:
            raise StoreError(f"{where}: malformed counts, files or episodes_range")
        return m

    @classmethod
    def load(cls, shard_dir: Path) -> "ShardManifest":
        path = Path(shard_dir) / layout.SHARD_MANIFEST
        try:
            data = json.loads(path.read_text())
        except OSError as e:
            raise StoreError(f"{path}: {e.strerror or e}") from None
        except ValueError:
            raise StoreError(f"{path}: not valid JSON") from None
        return cls.from_dict(data, str(path))

    def save(self, shard_dir: Path) -> None:
        write_json_atomic(Path(shard_dir) / layout.SHARD_MANIFEST, self.to_dict())

    def files_present(self, shard_dir: Path) -> bool:
        """Every file listed exists at its recorded size (the cheap check; validate hashes)."""
        try:
            return all((Path(shard_dir) / f).stat().st_size == info["bytes"] for f, info in self.files.items())
        except (OSError, KeyError, TypeError):
            return False


def shard_dirs(root: Path) -> list[Path]:
    """Every shard directory under root (not the temporary ones of runs under way), sorted;
    a StoreError if root holds no dataset at all."""
    d = layout.shards_dir(root)
    if not d.is_dir():
        raise StoreError(f"{root} holds no dataset (no shards/ directory); make one with `datagen rollout`")
    return [p for p in sorted(d.iterdir()) if p.is_dir() and not p.name.startswith(layout.TMP_PREFIX)]


def finished_shards(root: Path) -> list[tuple[Path, ShardManifest]]:
    """The shards of a dataset: directories whose manifest reads (it is written last, so a
    shard without one does not exist). A finished shard whose files are damaged is still
    returned: readers then fail naming the file, and validate names the fault."""
    out = []
    for path in shard_dirs(root):
        try:
            out.append((path, ShardManifest.load(path)))
        except StoreError:
            continue
    return out


@dataclass
class DatasetManifest:
    """OUT/manifest.json: every run (its config and hash) and every shard (counts, manifest sha256)."""

    runs: list = field(default_factory=list)
    shards: dict = field(default_factory=dict)
    dagger: list | None = None  # DAgger rounds, as `datagen dagger` records them
    delivered: list | None = None  # a recipe's slices: target and delivered samples
    schema_version: int = layout.SCHEMA_VERSION

    @classmethod
    def load(cls, root: Path) -> "DatasetManifest":
        path = layout.dataset_manifest(root)
        if not path.exists():
            return cls()
        try:
            d = json.loads(path.read_text())
        except (OSError, ValueError):
            raise StoreError(f"{path} is not valid JSON; run `datagen validate {root}` to inspect the dataset") from None
        if not isinstance(d, dict) or d.get("schema_version") != layout.SCHEMA_VERSION:
            raise StoreError(f"{path}: not a dataset manifest of schema version {layout.SCHEMA_VERSION}")
        runs, shards = d.get("runs", []), d.get("shards", {})
        if not isinstance(runs, list) or not isinstance(shards, dict):
            raise StoreError(f"{path}: malformed runs or shards")
        return cls(runs, shards, d.get("dagger"), d.get("delivered"))

    def save(self, root: Path) -> None:
        d = {"schema_version": self.schema_version, "runs": self.runs, "shards": self.shards}
        for key in ("dagger", "delivered"):
            if getattr(self, key) is not None:
                d[key] = getattr(self, key)
        write_json_atomic(layout.dataset_manifest(root), d)


def record_run(root: Path, config: dict, config_hash: str, command: str) -> None:
    m = DatasetManifest.load(root)
    now = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    same = [r for r in m.runs if r.get("config_hash") == config_hash]
    if same:
        for r in same:
            r.setdefault("resumed_utc", []).append(now)
    else:
        m.runs.append({"config": config, "config_hash": config_hash, "command": command, "started_utc": now})
    m.save(root)


def record_shard(root: Path, manifest: ShardManifest) -> None:
    m = DatasetManifest.load(root)
    d = layout.shard_dir(root, manifest.shard)
    m.shards[manifest.shard] = {
        "config_hash": manifest.config_hash, "task": manifest.task, "source": manifest.source,
        "split": manifest.split, "shard_index": manifest.shard_index, "counts": manifest.counts,
        "manifest_sha256": file_sha256(d / layout.SHARD_MANIFEST),
    }
    m.save(root)


def record_dagger_round(root: Path, record: dict) -> None:
    m = DatasetManifest.load(root)
    m.dagger = [r for r in (m.dagger or []) if r.get("round") != record["round"]] + [record]
    m.save(root)


def record_delivered(root: Path, rows: list[dict]) -> None:
    m = DatasetManifest.load(root)
    m.delivered = rows
    m.save(root)

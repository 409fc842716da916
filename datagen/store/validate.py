"""`datagen validate`: prove a dataset is whole, or name the shard, the file and the fault.

Checks, shard by shard: the manifest parses and carries the current schema version;
every file it lists exists with its recorded size and sha256; nothing unlisted but temp
files sits beside them; each table's schema and row count match; frames run 0..N-1 for
every episode, one row group per episode; every sample points at frames that exist;
every JPEG decodes; an MCAP reads in full with CRC checks and has its index; the dataset manifest lists the shard with its manifest's sha256; a
directory without a manifest is reported as an incomplete shard.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from datagen.errors import StoreError
from datagen.store import layout, overlay
from datagen.store.manifest import DatasetManifest, ShardManifest
from datagen.store.mcap_reader import check
from datagen.store.schema import arrow_schema
from datagen.store.sha import file_sha256


@dataclass(frozen=True)
class Fault:
    shard: str
    file: str
    what: str

    def __str__(self) -> str:
        return f"{self.shard}/{self.file}: {self.what}" if self.file else f"{self.shard}: {self.what}"


@dataclass
class Report:
    shards: int
    episodes: int
    frames: int
    samples: int
    faults: list[Fault]

    @property
    def ok(self) -> bool:
        return not self.faults


def validate(root: Path, decode: bool = True, progress=None) -> Report:
    """Every check on every shard under root; `progress(shard)` after each shard."""
    root = Path(root)
    faults: list[Fault] = []
    report = Report(0, 0, 0, 0, faults)
    shards_dir = layout.shards_dir(root)
    if not shards_dir.is_dir():
        faults.append(Fault(str(root), "", "no shards/ directory: not a datagen dataset"))
        return report
    top = None
    if not layout.dataset_manifest(root).exists():
        faults.append(Fault(str(root), layout.DATASET_MANIFEST, "missing: not a finished datagen dataset"))
    else:
        try:
            top = DatasetManifest.load(root)
        except StoreError as e:
            faults.append(Fault(str(root), layout.DATASET_MANIFEST, f"unreadable dataset manifest ({e})"))
    for d in sorted(shards_dir.iterdir()):
        if d.name.startswith(layout.TMP_PREFIX):
            continue
        before = len(faults)
        counts = _shard(d, faults, decode)
        if progress:
            progress(d.name)
        if counts:
            report.shards += 1
            report.episodes += counts["episodes"]
            report.frames += counts["frames"]
            report.samples += counts["samples"]
        if top is not None and len(faults) == before:
            entry = top.shards.get(d.name)
            if entry is None:
                faults.append(Fault(d.name, "", "not listed in the dataset manifest"))
            elif entry.get("manifest_sha256") != file_sha256(d / layout.SHARD_MANIFEST):
                faults.append(Fault(d.name, layout.SHARD_MANIFEST, "sha256 differs from the dataset manifest's record"))
    if top is not None:
        for name in top.shards:
            if not (shards_dir / name).is_dir():
                faults.append(Fault(name, "", "listed in the dataset manifest but missing on disk"))
    return report


def _shard(d: Path, faults: list[Fault], decode: bool) -> dict | None:
    name = d.name
    if not d.is_dir() or layout.ShardName.parse(name) is None:
        faults.append(Fault(name, "", "not a shard directory name"))
        return None
    if not (d / layout.SHARD_MANIFEST).exists():
        faults.append(Fault(name, layout.SHARD_MANIFEST, "missing: an incomplete shard (rerun with --resume)"))
        return None
    try:
        m = ShardManifest.load(d)
    except StoreError as e:
        faults.append(Fault(name, layout.SHARD_MANIFEST, str(e).split(": ", 1)[-1]))
        return None
    files = m.files
    intact = True
    for fname, info in files.items():
        path = d / fname
        if not path.exists():
            faults.append(Fault(name, fname, "missing"))
            intact = False
        elif path.stat().st_size != info.get("bytes"):
            faults.append(Fault(name, fname, f"size {path.stat().st_size} bytes, manifest says {info.get('bytes')} "
                                             "(truncated or replaced)"))
            intact = False
        elif file_sha256(path) != info.get("sha256"):
            faults.append(Fault(name, fname, "sha256 differs from the manifest (corrupted or swapped)"))
            intact = False
    for path in d.iterdir():
        if path.name not in (layout.SHARD_MANIFEST, layout.OVERLAYS_DIR) and path.name not in files:
            faults.append(Fault(name, path.name, "not listed in the shard manifest"))
    for table in layout.TABLES:
        if layout.table_file(table) not in files:
            faults.append(Fault(name, layout.table_file(table), "not listed in the shard manifest"))
            intact = False
    if not intact:
        return None
    tables = {}
    for table in layout.TABLES:
        fname = layout.table_file(table)
        try:
            pf = pq.ParquetFile(d / fname)
        except (OSError, pa.ArrowException) as e:
            faults.append(Fault(name, fname, f"not readable as Parquet ({str(e).splitlines()[0]})"))
            return None
        if not pf.schema_arrow.remove_metadata().equals(arrow_schema(table).remove_metadata()):
            faults.append(Fault(name, fname, "schema differs from schemas/v1"))
        rows = files[fname].get("rows")
        if pf.metadata.num_rows != rows:
            faults.append(Fault(name, fname, f"{pf.metadata.num_rows} rows, manifest says {rows}"))
        tables[table] = pf
    _contents(name, tables, faults, decode)
    _overlays(d, tables, faults)
    for fname in files:
        if fname.endswith(".mcap"):
            try:
                counts = check(d / fname)
                frames = tables["frames"].metadata.num_rows
                if counts.get("/camera/rgb", 0) != frames:
                    faults.append(Fault(name, fname, f"{counts.get('/camera/rgb', 0)} images for {frames} frames"))
            except StoreError as e:
                faults.append(Fault(name, fname, str(e).split(": ", 1)[-1]))
    c = m.counts
    return {"episodes": c.get("episodes", 0), "frames": c.get("frames", 0), "samples": c.get("samples", 0)}


def _overlays(d: Path, tables: dict, faults: list[Fault]) -> None:
    """Each overlay: its own files and manifest, made for this shard, its samples pointing
    at frames the shard has."""
    root = layout.overlays_dir(d)
    if not root.is_dir():
        return
    lengths = dict(zip(*tables["episodes"].read(columns=["episode_id", "num_frames"]).to_pydict().values()))
    for p in sorted(root.iterdir()):
        if p.name.startswith(layout.TMP_PREFIX):
            continue
        if not (p / layout.OVERLAY_MANIFEST).exists():
            faults.append(Fault(d.name, f"overlays/{p.name}", "overlay without a manifest (incomplete); "
                                                              "rerun the command that made it"))
            continue
        found = overlay.check(d, p.name)
        faults += [Fault(d.name, f, why) for f, why in found]
        if found:
            continue
        samples = overlay.read(d, p.name, "samples", ["sample_id", "episode_id", "start_step", "step"])
        for r in samples.to_pylist() if samples is not None else []:
            n = lengths.get(r["episode_id"])
            if n is None or not 0 <= r["start_step"] <= r["step"] < n:
                faults.append(Fault(d.name, f"{layout.OVERLAYS_DIR}/{p.name}/{layout.table_file('samples')}",
                                    f"sample {r['sample_id']} points at frames the shard does not have"))
                break


def _contents(name: str, tables: dict, faults: list[Fault], decode: bool) -> None:
    episodes = tables["episodes"].read(columns=["episode_id", "num_frames"]).to_pylist()
    frames = tables["frames"]
    if frames.metadata.num_row_groups != len(episodes):
        faults.append(Fault(name, layout.table_file("frames"), f"{frames.metadata.num_row_groups} row groups for "
                                                     f"{len(episodes)} episodes"))
        return
    num_frames = {}
    for k, ep in enumerate(episodes):
        group = frames.read_row_group(k, columns=["episode_id", "step"] + (["rgb"] if decode else []))
        ids = set(group.column("episode_id").to_pylist())
        if ids != {ep["episode_id"]} or group.column("step").to_pylist() != list(range(ep["num_frames"])):
            faults.append(Fault(name, layout.table_file("frames"), f"row group {k} does not hold frames 0..{ep['num_frames'] - 1} "
                                                         f"of {ep['episode_id']}"))
            continue
        num_frames[ep["episode_id"]] = ep["num_frames"]
        if decode:
            for step, blob in enumerate(group.column("rgb")):
                if cv2.imdecode(np.frombuffer(blob.as_py(), np.uint8), cv2.IMREAD_COLOR) is None:
                    faults.append(Fault(name, layout.table_file("frames"), f"{ep['episode_id']} step {step}: JPEG does not decode"))
                    break
    samples = tables["samples"].read(columns=["sample_id", "episode_id", "start_step", "step"]).to_pylist()
    seen = set()
    for s in samples:
        n = num_frames.get(s["episode_id"])
        if s["sample_id"] in seen:
            faults.append(Fault(name, layout.table_file("samples"), f"duplicate sample id {s['sample_id']}"))
        seen.add(s["sample_id"])
        if n is None:
            faults.append(Fault(name, layout.table_file("samples"), f"{s['sample_id']} points at episode {s['episode_id']}, "
                                                          "which has no frames here"))
        elif not 0 <= s["start_step"] <= s["step"] < n:
            faults.append(Fault(name, layout.table_file("samples"), f"{s['sample_id']} points at frames {s['start_step']}.."
                                                          f"{s['step']} of an episode of {n}"))

"""Overlays: rows added to a finished shard without touching its files.

An overlay is a directory `<shard>/overlays/<name>/` holding Parquet tables of the
shard's own schemas (instructions, samples) and a manifest written last that records the
sha256 of the shard manifest it extends: if the shard is ever rewritten, the overlay no
longer matches and `datagen validate` says so. Written to a temporary name and renamed.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pyarrow.parquet as pq

from datagen.errors import StoreError
from datagen.store import layout
from datagen.store.parquet_sink import write_table
from datagen.store.schema import arrow_schema
from datagen.store.sha import file_sha256, write_json_atomic

TABLES = ("instructions", "samples")


def write(shard: Path, name: str, tables: dict[str, dict], info: dict) -> Path:
    """Write (or replace) overlay `name` of `shard` with these column dicts."""
    final = layout.overlays_dir(shard) / name
    tmp = layout.overlays_dir(shard) / f"{layout.TMP_PREFIX}{name}-{os.getpid()}"
    try:
        if tmp.exists():
            shutil.rmtree(tmp)
        tmp.mkdir(parents=True)
        files = {}
        for table, cols in tables.items():
            if table not in TABLES:
                raise ValueError(f"an overlay holds {TABLES}, not {table}")
            fname = layout.table_file(table)
            write_table(tmp / fname, table, cols)
            files[fname] = {"bytes": (tmp / fname).stat().st_size, "sha256": file_sha256(tmp / fname),
                            "rows": len(cols["episode_id"])}
        manifest = {**info, "overlay": name, "shard": shard.name, "schema_version": layout.SCHEMA_VERSION,
                    "shard_manifest_sha256": file_sha256(shard / layout.SHARD_MANIFEST), "files": files}
        write_json_atomic(tmp / layout.OVERLAY_MANIFEST, manifest)
        if final.exists():
            shutil.rmtree(final)
        os.replace(tmp, final)
    except OSError as e:
        shutil.rmtree(tmp, ignore_errors=True)
        raise StoreError(f"cannot write overlay {final}: {e.strerror or e}; free space or fix permissions, "
                         "then run the command again") from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return final


def names(shard: Path) -> list[str]:
    d = layout.overlays_dir(shard)
    if not d.is_dir():
        return []
    return sorted(p.name for p in d.iterdir() if p.is_dir() and not p.name.startswith(layout.TMP_PREFIX)
                  and (p / layout.OVERLAY_MANIFEST).exists())


def read(shard: Path, name: str, table: str, columns=None):
    """One table of an overlay (None if the overlay has none), errors as StoreError."""
    path = layout.overlays_dir(shard) / name / layout.table_file(table)
    if not path.exists():
        return None
    try:
        return pq.read_table(path, columns=columns)
    except Exception as e:  # noqa: BLE001 (pyarrow raises many kinds; the user needs the file named)
        raise StoreError(f"{path}: cannot be read ({str(e).splitlines()[0]}); run `datagen validate`") from None


def rows(shard: Path, name: str, table: str) -> int:
    """How many rows one table of an overlay holds (0 if it has none), from its metadata."""
    path = layout.overlays_dir(shard) / name / layout.table_file(table)
    if not path.exists():
        return 0
    try:
        return pq.read_metadata(path).num_rows
    except Exception as e:  # noqa: BLE001
        raise StoreError(f"{path}: cannot be read ({str(e).splitlines()[0]}); run `datagen validate`") from None


def check(shard: Path, name: str) -> list[tuple[str, str]]:
    """(file, fault) for everything wrong with one overlay."""
    d = layout.overlays_dir(shard) / name
    faults = []
    try:
        m = json.loads((d / layout.OVERLAY_MANIFEST).read_text())
    except (OSError, ValueError) as e:
        return [(f"overlays/{name}/manifest.json", f"unreadable ({e})")]
    try:
        if m.get("shard_manifest_sha256") != file_sha256(shard / layout.SHARD_MANIFEST):
            faults.append((f"overlays/{name}/manifest.json", "made for another version of this shard "
                           "(shard manifest sha256 differs); rerun `datagen augment`"))
    except OSError:
        pass  # the shard's own checks report its missing manifest
    listed = set(m.get("files", {}))
    for p in d.iterdir():
        if p.name not in listed | {layout.OVERLAY_MANIFEST}:
            faults.append((f"overlays/{name}/{p.name}", "not listed in the overlay manifest"))
    for fname, info in m.get("files", {}).items():
        path = d / fname
        where = f"overlays/{name}/{fname}"
        if not path.exists():
            faults.append((where, "missing"))
            continue
        if path.stat().st_size != info.get("bytes"):
            faults.append((where, f"size {path.stat().st_size}, manifest says {info.get('bytes')}"))
            continue
        if file_sha256(path) != info.get("sha256"):
            faults.append((where, "sha256 differs from the overlay manifest"))
            continue
        try:
            pf = pq.ParquetFile(path)
            table = fname.removesuffix(".parquet")
            if not pf.schema_arrow.remove_metadata().equals(arrow_schema(table).remove_metadata()):
                faults.append((where, "schema differs from schemas/v1"))
            elif pf.metadata.num_rows != info.get("rows"):
                faults.append((where, f"{pf.metadata.num_rows} rows, manifest says {info.get('rows')}"))
        except Exception as e:  # noqa: BLE001
            faults.append((where, f"unreadable Parquet ({str(e).splitlines()[0]})"))
    return faults

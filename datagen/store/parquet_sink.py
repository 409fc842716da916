"""The Parquet sink: one shard written to a temporary directory, renamed into place whole.

Lifecycle: `with ShardWriter(...) as w: w.add_episode(...); ...; w.finish(...)`. Frames are
streamed to `frames.parquet` one row group per episode (JPEG column uncompressed, without
dictionary or statistics; the rest zstd), so memory holds at most one episode of frames.
`finish` closes every file, records bytes, rows and sha256 in `manifest.json` (written
last), then renames the directory to the shard's name. Leaving the block without
`finish` (an exception, Ctrl-C) deletes the temporary directory: a shard appears whole or
not at all.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from datagen.errors import StoreError
from datagen.store import layout
from datagen.store.manifest import ShardManifest
from datagen.store.schema import arrow_schema, schema_sha256
from datagen.store.sha import file_sha256

UNCOMPRESSED = {"frames": ("rgb",)}


def writer_options(table: str) -> dict:
    raw = UNCOMPRESSED.get(table, ())
    names = arrow_schema(table).names
    return {
        "compression": {n: ("NONE" if n in raw else "ZSTD") for n in names},
        "use_dictionary": [n for n in names if n not in raw],
        "write_statistics": [n for n in names if n not in raw],
    }


def write_table(path: Path, table: str, columns: dict) -> None:
    """Write a whole table in one go (the small tables of a shard)."""
    tbl = pa.Table.from_pydict(columns, schema=arrow_schema(table))
    pq.write_table(tbl, path, **writer_options(table))


class ShardWriter:
    def __init__(self, root: Path, name: layout.ShardName, header: ShardManifest):
        self.root, self.name, self.header = Path(root), name, header
        self.tmp = layout.tmp_shard_dir(self.root, name, os.getpid())
        self.final = layout.shard_dir(self.root, name)
        self.rows = {t: {f: [] for f in arrow_schema(t).names} for t in ("episodes", "samples", "instructions")}
        self.frame_rows = 0
        self.extra_files: list[str] = []
        self._frames: pq.ParquetWriter | None = None
        self._done = False

    def __enter__(self) -> "ShardWriter":
        try:
            if self.tmp.exists():
                shutil.rmtree(self.tmp)
            self.tmp.mkdir(parents=True)
            self._frames = pq.ParquetWriter(self.tmp / layout.table_file("frames"), arrow_schema("frames"),
                                            **writer_options("frames"))
        except OSError as e:
            raise StoreError(f"cannot write shard {self.name} under {self.root}: {e.strerror or e}") from None
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if not self._done:
            if self._frames is not None:
                try:
                    self._frames.close()
                except Exception:
                    pass
            shutil.rmtree(self.tmp, ignore_errors=True)

    def path(self, filename: str) -> Path:
        """Where a sink beside this one (MCAP) writes its file; listed in the manifest."""
        self.extra_files.append(filename)
        return self.tmp / filename

    def add_episode(self, episode: dict, frames: dict, samples: dict, instructions: dict) -> None:
        """Append one episode: its row, its frames (column lists), its samples and instructions."""
        try:
            self._frames.write_table(pa.Table.from_pydict(frames, schema=arrow_schema("frames")),
                                     row_group_size=max(len(frames["step"]), 1))
        except OSError as e:  # a full disk, a file-size limit: the temp shard is dropped on exit
            raise StoreError(f"writing shard {self.name} under {self.root} failed: {e.strerror or e} "
                             f"(is the disk full?); free space and rerun with --resume") from None
        self.frame_rows += len(frames["step"])
        for table, cols in (("episodes", episode), ("samples", samples), ("instructions", instructions)):
            store = self.rows[table]
            for k in store:
                v = cols[k]
                store[k].extend(v if isinstance(v, list) else [v])

    def finish(self, counts: dict) -> ShardManifest:
        """Close all files, write the manifest last, rename into place. Returns the manifest."""
        try:
            self._frames.close()
            for table, cols in self.rows.items():
                write_table(self.tmp / layout.table_file(table), table, cols)
            files = {}
            rows = {"frames": self.frame_rows, **{t: len(c["episode_id"]) for t, c in self.rows.items()}}
            for table in layout.TABLES:
                fname = layout.table_file(table)
                files[fname] = self._describe(fname, rows[table])
            for fname in self.extra_files:
                files[fname] = self._describe(fname, None)
            manifest = dataclasses.replace(
                self.header, shard=str(self.name), schema_version=layout.SCHEMA_VERSION, schema_sha256=schema_sha256(),
                counts={**counts, "episodes": rows["episodes"], "frames": rows["frames"], "samples": rows["samples"],
                        "instructions": rows["instructions"]},
                files=files)
            manifest.save(self.tmp)
            if self.final.exists():  # a stale shard without a valid manifest: it does not exist
                shutil.rmtree(self.final)
            os.replace(self.tmp, self.final)
            _fsync_dir(self.final.parent)
        except OSError as e:
            raise StoreError(f"writing shard {self.name} under {self.root} failed: {e.strerror or e} "
                             f"(is the disk full?); free space and rerun with --resume") from None
        self._done = True
        return manifest

    def _describe(self, fname: str, rows: int | None) -> dict:
        path = self.tmp / fname
        with open(path, "rb") as f:
            os.fsync(f.fileno())
        out = {"bytes": path.stat().st_size, "sha256": file_sha256(path)}
        if rows is not None:
            out["rows"] = rows
        return out


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)

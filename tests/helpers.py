"""Small readers used by tests to compare datasets (independent of datagen's own reader)."""

from __future__ import annotations

from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq


def read_all(root: Path, table: str) -> pa.Table:
    """Concatenate one table over every shard, sorted by its natural key."""
    parts = [pq.read_table(d / f"{table}.parquet") for d in sorted((Path(root) / "shards").iterdir())
             if not d.name.startswith(".")]
    tbl = pa.concat_tables(parts)
    keys = {"samples": [("sample_id", "ascending")], "frames": [("episode_id", "ascending"), ("step", "ascending")],
            "episodes": [("episode_id", "ascending")], "instructions": [("instruction_id", "ascending")]}[table]
    return tbl.sort_by(keys)


def same_data(a: Path, b: Path) -> bool:
    return all(read_all(a, t).equals(read_all(b, t)) for t in ("samples", "frames", "episodes", "instructions"))

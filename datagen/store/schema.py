"""The data contract, read from `schemas/v<N>/*.json` (the one place it is written down), which
ships inside the package as `datagen.schemas`."""

from __future__ import annotations

import hashlib
import json
from functools import lru_cache
from importlib.resources import files
from pathlib import Path

import pyarrow as pa

from datagen.store.layout import SCHEMA_VERSION

SCHEMAS_DIR = Path(str(files("datagen.schemas")))  # schemas/ of the repository, shipped in the package

_TYPES = {
    "string": pa.string(), "binary": pa.binary(), "bool": pa.bool_(), "int8": pa.int8(), "int32": pa.int32(),
    "int64": pa.int64(), "float32": pa.float32(), "float64": pa.float64(),
    "fixed_size_list<int8>[4]": pa.list_(pa.int8(), 4),
}


@lru_cache(maxsize=None)
def spec(table: str, version: int = SCHEMA_VERSION) -> dict:
    path = SCHEMAS_DIR / f"v{version}" / f"{table}.json"
    return json.loads(path.read_text())


@lru_cache(maxsize=None)
def arrow_schema(table: str, version: int = SCHEMA_VERSION) -> pa.Schema:
    fields = []
    for f in spec(table, version)["fields"]:
        fields.append(pa.field(f["name"], _TYPES[f["type"]], nullable=bool(f.get("nullable", False)),
                               metadata={"doc": f.get("doc", "")} if f.get("doc") else None))
    return pa.schema(fields, metadata={"datagen_table": table, "datagen_schema_version": str(version)})


def schema_sha256(version: int = SCHEMA_VERSION) -> str:
    """A fingerprint of the schema files, recorded in manifests."""
    h = hashlib.sha256()
    for path in sorted((SCHEMAS_DIR / f"v{version}").glob("*.json")):
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()

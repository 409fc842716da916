"""Storage: the on-disk layout, schemas, Parquet sink, manifests, lock, (later) reader and validate.

`store` takes plain records (dataclasses, dicts, Arrow tables), never a simulator.
"""

from datagen.store.reader import Dataset, open_dataset  # noqa: E402

__all__ = ["Dataset", "open_dataset"]

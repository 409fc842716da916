"""Reading datagen's MCAP back: the samples it holds, and whether it is whole.

Used by `validate` and by the test that proves MCAP and Parquet carry the same samples.
"""

from __future__ import annotations

import json
from pathlib import Path

from mcap.reader import make_reader

from datagen.errors import StoreError
from datagen.store import well_known as wk
from datagen.store.layout import sample_id


def check(path: Path) -> dict:
    """Read every record with CRC checks; require a summary with chunk indexes.
    Returns the message count per topic; raises StoreError naming the file otherwise."""
    try:
        with open(path, "rb") as f:
            reader = make_reader(f, validate_crcs=True)
            summary = reader.get_summary()
            if summary is None or not summary.chunk_indexes:
                raise StoreError(f"{path}: no summary or chunk index (not finished?)")
            counts: dict[str, int] = {}
            for _, channel, _ in reader.iter_messages():
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
            return counts
    except StoreError:
        raise
    except Exception as e:  # mcap raises its own errors, struct errors, EOFError...
        raise StoreError(f"{path}: not a readable MCAP ({type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''})") \
            from None


def nav_samples(path: Path) -> list[dict]:
    """The nav samples an MCAP holds, rebuilt from its /datagen/step messages, in the
    samples.parquet column names (video S = 0 .. T, label = next 4 actions)."""
    out = []
    with open(path, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages(topics=[wk.TOPIC_STEP]):
            m = json.loads(message.data)
            out.append({"sample_id": sample_id(m["episode_id"], "nav", 0, m["step"]), "episode_id": m["episode_id"],
                        "start_step": 0, "step": m["step"], "instruction": m["instruction"], "actions": m["label"]})
    return out

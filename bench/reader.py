"""Reader throughput: `open_dataset(...).episodes()` (every sample with its video) against
reading the JPEG column with pyarrow and decoding it with OpenCV alone, in one run.

Usage: python bench/reader.py [DIR]   (without DIR, a 4-shard 224x224 VLN dataset is made first)
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import cv2  # noqa: E402
import numpy as np  # noqa: E402
import pyarrow.parquet as pq  # noqa: E402

from datagen import runner  # noqa: E402
from datagen.config import RolloutConfig  # noqa: E402
from datagen.store import open_dataset  # noqa: E402


def raw(root: Path) -> tuple[float, int, int]:
    t = time.perf_counter()
    frames = nbytes = 0
    for path in sorted((root / "shards").glob("*/frames.parquet")):
        for blob in pq.read_table(path, columns=["rgb"]).column("rgb"):
            data = blob.as_py()
            nbytes += len(data)
            cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
            frames += 1
    return time.perf_counter() - t, frames, nbytes


def reader(root: Path) -> tuple[float, int, int]:
    t = time.perf_counter()
    samples = frames = 0
    for episode in open_dataset(root).episodes():
        frames += len(episode.frames)
        for s in episode.samples:
            samples += 1
            _ = s.video[-1]
    return time.perf_counter() - t, frames, samples


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir", nargs="?", type=Path)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = args.dir
        if root is None:
            root = Path(tmp) / "data"
            runner.run(RolloutConfig(episodes_per_shard=6), 4, root, workers=2, progress_bar=False)
        t_raw, frames, nbytes = raw(root)
        t_read, frames_r, samples = reader(root)
        t_raw2, _, _ = raw(root)  # again, so neither side is favoured by a warm cache
        t_raw = min(t_raw, t_raw2)
    mb = nbytes / 1e6
    print(f"raw pyarrow + cv2.imdecode: {frames / t_raw:.0f} frames/s, {mb / t_raw:.1f} MB/s")
    print(f"datagen reader: {samples / t_read:.0f} samples/s ({frames_r / t_read:.0f} frames/s, {mb / t_read:.1f} MB/s)")
    print(f"reader / raw = {t_raw / t_read:.2f}   (target >= 0.7)")


if __name__ == "__main__":
    main()

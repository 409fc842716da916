"""The reader where models are trained: run by `.ci/run` under Python 3.10 with a light install
(the wheel without its dependencies, plus numpy, pyarrow and opencv-python-headless), on a
dataset made by the full install. Checks from another angle than the reader: every sample's
video against the JPEGs decoded straight from frames.parquet.

Usage: python tests/reader_check.py DATASET_DIR
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np
import pyarrow.parquet as pq

from datagen.store import open_dataset


def main(root: Path) -> int:
    ds = open_dataset(root)
    frames = {}
    for shard in sorted((root / "shards").iterdir()):
        t = pq.read_table(shard / "frames.parquet", columns=["episode_id", "step", "rgb"]).to_pydict()
        for eid, step, rgb in zip(t["episode_id"], t["step"], t["rgb"]):
            frames[(eid, step)] = cv2.cvtColor(cv2.imdecode(np.frombuffer(rgb, np.uint8), cv2.IMREAD_COLOR),
                                               cv2.COLOR_BGR2RGB)
    n = 0
    for s in ds.samples():
        want = np.stack([frames[(s.episode_id, t)] for t in range(s.start_step, s.step + 1)])
        if s.video.shape != want.shape or not np.array_equal(s.video, want):
            print(f"FAULT {s.sample_id}: video differs from frames {s.start_step}..{s.step}")
            return 1
        n += 1
    if n != len(ds) or n == 0:
        print(f"FAULT len(ds) = {len(ds)}, iteration yields {n}")
        return 1
    heavy = sorted(m for m in ("mujoco", "ompl", "skfmm", "datagen.world") if m in sys.modules)
    if heavy:
        print(f"FAULT the reader loaded {heavy}")
        return 1
    print(f"reader on Python {sys.version.split()[0]}: {n} samples equal their frames; no simulator loaded")
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1])))

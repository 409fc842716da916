"""End-to-end throughput of `datagen rollout` against a bare render loop, storage overhead,
and the VLN expert's quality.

1. Runs a VLN rollout in-process (one worker), then re-renders exactly the stored poses of
   the same scenes with the same resolution and culling, timing only the render calls.
   Prints pipeline frames/s / bare frames/s (target >= 0.8).
2. Bytes on disk per frame (every shard file) against the mean stored JPEG size (target <= 1.15).
3. Expert SR / SPL / final distance over N planned episodes (target SR >= 0.98, SPL >= 0.9,
   final distance < 0.5 m).

Usage: python bench/pipeline.py [--size 224] [--shards 4] [--episodes-per-shard 8] [--expert-episodes 100]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("LP_NUM_THREADS", "0")  # as the runner's worker processes render

import numpy as np  # noqa: E402
import pyarrow.parquet as pq  # noqa: E402

from datagen import runner  # noqa: E402
from datagen.config import RolloutConfig  # noqa: E402
from datagen.episode import SceneContext  # noqa: E402
from datagen.identity import scene_seed  # noqa: E402
from datagen.planning import plan_one  # noqa: E402
from datagen.world import scenegen  # noqa: E402
from datagen.world.actions import Pose  # noqa: E402
from datagen.world.sim import Sim  # noqa: E402


def bare_render_seconds(root: Path, config: RolloutConfig) -> tuple[float, int]:
    """Render every stored pose again, scene by scene, timing only `Sim.render`."""
    seconds, frames = 0.0, 0
    for d in sorted((root / "shards").iterdir()):
        episodes = pq.read_table(d / "episodes.parquet", columns=["episode_id", "scene_seed", "camera_height",
                                                                   "hfov_deg"]).to_pylist()
        poses = pq.read_table(d / "frames.parquet", columns=["episode_id", "x", "y", "yaw"]).to_pylist()
        by_episode: dict[str, list] = {}
        for p in poses:
            by_episode.setdefault(p["episode_id"], []).append(Pose(p["x"], p["y"], p["yaw"]))
        sim, current = None, None
        for ep in episodes:
            if ep["scene_seed"] != current:
                if sim:
                    sim.close()
                spec = scenegen.generate(ep["scene_seed"], max_radius=scenegen.radius_for(config.radius_m[1]))
                sim, current = Sim(spec, config.width, config.height, config.hfov_deg), ep["scene_seed"]
            t = time.perf_counter()
            for pose in by_episode[ep["episode_id"]]:
                sim.render(pose, ep["camera_height"])
            seconds += time.perf_counter() - t
            frames += len(by_episode[ep["episode_id"]])
        if sim:
            sim.close()
    return seconds, frames


def storage(root: Path) -> tuple[float, float]:
    total, frames, jpeg = 0, 0, 0
    for d in (root / "shards").iterdir():
        total += sum(f.stat().st_size for f in d.iterdir())
        rgb = pq.read_table(d / "frames.parquet", columns=["rgb"]).column("rgb")
        frames += len(rgb)
        jpeg += sum(len(b.as_py()) for b in rgb)
    return total / frames, jpeg / frames


def expert_quality(n: int) -> dict:
    config = RolloutConfig(split="val")
    ctxs, sr, spl, fd, dropped, spl_geo = {}, [], [], [], 0, []
    for i in range(n):
        seed = scene_seed(config, i)
        if seed not in ctxs:
            ctxs = {seed: SceneContext.build(scenegen.generate(seed))}
        plan, why = plan_one(config, ctxs[seed], i, keep_failures=True)
        if plan is None:
            dropped += 1
            continue
        sr.append(plan.success)
        spl.append(plan.metrics["spl"])
        m = plan.metrics  # SPL against the straight start-to-goal geodesic, ignoring the landmarks
        spl_geo.append(plan.success * m["geodesic_distance"] / max(m["path_length"], m["geodesic_distance"]))
        fd.append(plan.metrics["distance_to_goal"])
    return {"episodes": len(sr), "unsampled": dropped, "SR": float(np.mean(sr)), "SPL": float(np.mean(spl)),
            "SPL_vs_start_goal_geodesic": float(np.mean(spl_geo)),
            "final_distance_m": float(np.mean(fd))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=224)
    ap.add_argument("--shards", type=int, default=8)
    ap.add_argument("--episodes-per-shard", type=int, default=8)
    ap.add_argument("--expert-episodes", type=int, default=100)
    args = ap.parse_args()
    config = RolloutConfig(width=args.size, height=args.size, episodes_per_shard=args.episodes_per_shard)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "data"
        report = runner.run(config, args.shards, root, workers=1, progress_bar=False)
        pipe_fps = report.frames / report.seconds
        bare_s, bare_frames = bare_render_seconds(root, config)
        per_frame, jpeg = storage(root)
    bare_fps = bare_frames / bare_s
    print(f"pipeline: {report.frames} frames in {report.seconds:.1f} s = {pipe_fps:.0f} frames/s "
          f"({args.size}x{args.size}, 1 worker)")
    print(f"bare render loop, same scenes and poses: {bare_fps:.0f} frames/s")
    print(f"pipeline / bare = {pipe_fps / bare_fps:.2f}   (target >= 0.8)")
    print(f"bytes on disk per frame {per_frame:.0f}, mean JPEG {jpeg:.0f}: ratio {per_frame / jpeg:.3f}   (target <= 1.15)")
    q = expert_quality(args.expert_episodes)
    print("expert over val episodes:", json.dumps({k: round(v, 3) if isinstance(v, float) else v for k, v in q.items()}))


if __name__ == "__main__":
    main()

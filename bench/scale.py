"""Scaling from 1 to 2 workers: the pipeline's, beside a bare render loop's own, measured in
the same run on the same machine (so the comparison holds however fast or noisy it is),
and the projected core-hours of manifests/uninavid-3.6m.toml at the measured speed.

Bare loop: 1 process rendering F frames, then 2 processes rendering F frames each at
once (same scene, same poses, 224x224), timed from a barrier after every process has
started and rendered once. Pipeline: `datagen rollout` of the same VLN shards, timed alike
in its steady state: from the moment every worker has finished an episode to the last
episode, so the 0.7 s a fresh worker process spends starting (Python, MuJoCo, EGL) does
not count; whole-run figures, start-up included, are printed too.

The bare loop's one process uses one core. A pipeline worker left free uses more: its
planner process and its JPEG/Parquet threads run on the idle second core. So the target
(scaling >= 0.9 x bare) is checked like for like, with the 1-worker run held to one core
(as `taskset -c 0` or a 1-CPU cluster slot would; the runner then plans inline) against
2 workers on 2 cores. The 1-worker run free to use the idle core is printed beside it.
Usage: python bench/scale.py [--shards 8] [--episodes-per-shard 8] [--frames 1500] [--repeats 3]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import statistics
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("LP_NUM_THREADS", "0")

from datagen import recipe, runner  # noqa: E402
from datagen.config import RolloutConfig  # noqa: E402
from datagen.executors import usable_cores  # noqa: E402

MANIFEST = Path(__file__).resolve().parents[1] / "manifests" / "uninavid-3.6m.toml"


def _render_loop(frames: int, size: int, start, done) -> None:
    import numpy as np

    from datagen.episode import SceneContext
    from datagen.tasks.common import main_component
    from datagen.world import scenegen
    from datagen.world.sim import Sim

    spec = scenegen.generate(3)
    nm = SceneContext.build(spec).navmap(0.2)
    ii, jj = np.nonzero(main_component(nm))
    rng = np.random.default_rng(0)
    picks = rng.integers(len(ii), size=frames)
    poses = [(*nm.frame.to_world(int(ii[k]), int(jj[k])), float(rng.uniform(-3, 3))) for k in picks]
    sim = Sim(spec, size, size)
    sim.render(poses[0], 1.0)
    start.wait()
    t0 = time.perf_counter()
    for p in poses:
        sim.render(p, 1.0)
    done.put(time.perf_counter() - t0)
    sim.close()


def bare_fps(processes: int, frames: int, size: int) -> float:
    ctx = mp.get_context("spawn")
    start, done = ctx.Barrier(processes + 1), ctx.Queue()
    procs = [ctx.Process(target=_render_loop, args=(frames, size, start, done)) for _ in range(processes)]
    for p in procs:
        p.start()
    start.wait()
    t0 = time.perf_counter()
    for _ in procs:
        done.get()
    wall = time.perf_counter() - t0
    for p in procs:
        p.join()
    return processes * frames / wall


def pipeline_fps(workers: int, shards: int, per_shard: int, size: int) -> tuple[float, float]:
    """(steady frames/s, whole-run frames/s) of `datagen rollout` with this many workers."""
    config = RolloutConfig(task="vln", episodes_per_shard=per_shard, width=size, height=size)
    ticks = []  # (time, frames) as episodes finish
    with tempfile.TemporaryDirectory() as d:
        report = runner.run(config, shards, Path(d), workers=workers, progress_bar=False,
                            on_progress=lambda episodes, frames: ticks.append((time.perf_counter(), frames)))
    t0 = ticks[workers - 1][0]  # by now every worker has finished an episode
    steady = sum(f for _, f in ticks[workers:]) / (ticks[-1][0] - t0)
    return steady, report.frames / report.seconds


def on_one_core(fn, *args):
    """fn(*args) with this process (and every process it starts) held to one core, as a
    1-CPU cluster slot or `taskset -c 0` would: the runner then plans inline."""
    cores = os.sched_getaffinity(0)
    os.sched_setaffinity(0, {min(cores)})
    try:
        return fn(*args)
    finally:
        os.sched_setaffinity(0, cores)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--shards", type=int, default=8)
    ap.add_argument("--episodes-per-shard", type=int, default=8)
    ap.add_argument("--frames", type=int, default=1500)
    ap.add_argument("--size", type=int, default=224)
    ap.add_argument("--repeats", type=int, default=3, help="interleaved repetitions; medians are compared")
    args = ap.parse_args()
    job = (args.shards, args.episodes_per_shard, args.size)
    runs = {k: [] for k in ("b1", "b2", "p1", "p2", "c1", "w1", "w2")}
    for _ in range(args.repeats):  # interleaved, so a slow spell of the machine hits all of them alike
        runs["b1"].append(bare_fps(1, args.frames, args.size))
        runs["b2"].append(bare_fps(2, args.frames, args.size))
        for n in (1, 2):
            steady, whole = pipeline_fps(n, *job)
            runs[f"p{n}"].append(steady)
            runs[f"w{n}"].append(whole)
        runs["c1"].append(on_one_core(pipeline_fps, 1, *job)[0])
    b1, b2, p1, p2, c1, w1, w2 = (statistics.median(runs[k]) for k in runs)
    bare = b2 / b1
    print("runs (frames/s): " + "; ".join(f"{k} " + ", ".join(f"{v:.0f}" for v in vs) for k, vs in runs.items()))
    print(f"bare render loop: 1 process {b1:.0f} frames/s, 2 processes {b2:.0f} frames/s: scaling {bare:.2f}")
    print(f"pipeline, steady, 1 worker on 1 core -> 2 workers on 2 cores: {c1:.0f} -> {p2:.0f} frames/s: "
          f"scaling {p2 / c1:.2f} = {p2 / c1 / bare:.2f} of bare (target >= 0.9)")
    print(f"pipeline, steady, 1 worker free to use the idle core -> 2 workers: {p1:.0f} -> {p2:.0f} frames/s: "
          f"scaling {p2 / p1:.2f} = {p2 / p1 / bare:.2f} of bare")
    print(f"pipeline, whole runs with start-up (unpinned): {w1:.0f} -> {w2:.0f} frames/s: "
          f"scaling {w2 / w1:.2f} = {w2 / w1 / bare:.2f} of bare")
    r = recipe.load(MANIFEST)
    frames = sum(s.planned_frames for s in recipe.plan(r))
    cores = usable_cores()
    per_core = p2 / min(2, cores)
    print(f"uninavid-3.6m: {frames:,d} frames at VLN's {per_core:.0f} frames per core-second = "
          f"{frames / per_core / 3600:,.1f} core-hours ({frames / p2 / 3600:,.1f} h on this {cores}-core machine; "
          "following plans slower, so the recipe's --dry-run estimates with its own, lower figure)")


if __name__ == "__main__":
    main()

"""Long fault campaigns and memory, beyond what the tests run.

1. Kill campaign: N seeded kill points (the whole run's process group, or one worker, after
   a seeded number of finished shards plus a seeded delay); after each, `--resume` must
   finish the dataset and it must equal an uninterrupted run (rows and pixels), with no
   temp files left.
2. Memory: resident memory of one rendering process after each of several shards (flat:
   no growth with episodes or shards), and the peak of a 500-step episode at 640x480 against
   its JPEGs and its raw frames.
Usage: python bench/faults.py [--kills 10] [--shards 10] [--memory-shards 24]
"""

from __future__ import annotations

import argparse
import os
import random
import resource
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from datagen import cli  # noqa: E402
from tests.helpers import same_data  # noqa: E402

SMALL = ["--width", "64", "--height", "48", "--quiet", "--episodes-per-scene", "4"]


def _args(shards: int) -> list[str]:
    return ["--shards", str(shards), "--episodes-per-shard", "2", *SMALL, "--workers", "2"]


def _workers(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
                if ppid == pid and b"spawn_main" in (d / "cmdline").read_bytes():
                    out.append(int(d.name))
            except (OSError, ValueError):
                continue
    return out


def kill_campaign(kills: int, shards: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        whole = Path(tmp) / "whole"
        assert cli.main(["rollout", "--out", str(whole), *_args(shards)]) == 0
        ok = landed = 0
        for k in range(kills):
            rng = random.Random(k)
            out = Path(tmp) / f"k{k}"
            mode = rng.choice(["run", "worker"])
            after, delay = rng.randrange(shards - 2), rng.uniform(0.0, 0.6)
            p = subprocess.Popen([sys.executable, "-m", "datagen.cli", "rollout", "--out", str(out), *_args(shards)],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
            while p.poll() is None and len(list((out / "shards").glob("*/manifest.json"))) < after:
                time.sleep(0.02)
            time.sleep(delay)
            if p.poll() is None:
                if mode == "run":
                    os.killpg(p.pid, signal.SIGKILL)
                elif _workers(p.pid):
                    os.kill(_workers(p.pid)[0], signal.SIGKILL)
            p.wait()
            landed += p.returncode != 0
            assert cli.main(["rollout", "--out", str(out), *_args(shards), "--resume"]) == 0
            leftovers = list((out / "shards").glob(".tmp-*"))
            same = same_data(out, whole) and not leftovers and cli.main(["validate", str(out)]) == 0
            ok += same
            print(f"kill {k}: {mode} after {after} shards + {delay:.2f} s (exit {p.returncode}): "
                  f"{'same dataset' if same else 'DIFFERENT'}")
        print(f"kill campaign: {landed}/{kills} kills landed before the run ended; {ok}/{kills} resumed runs "
              "equal the uninterrupted one")


def _rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def memory(shards: int) -> None:
    from datagen.config import RolloutConfig
    from datagen.identity import scene_seed, shard_name
    from datagen.planning import close_planner, plan_one
    from datagen.shard import run_shard
    from datagen.store.manifest import ShardManifest

    config = RolloutConfig(task="vln", episodes_per_shard=4, width=96, height=96)
    with tempfile.TemporaryDirectory() as tmp:
        rss = []
        for k in range(shards):  # one rendering process, shard after shard, as a worker runs them
            run_shard(config, k, Path(tmp))
            rss.append(_rss_mb())
        close_planner()
    half = len(rss) // 2
    print(f"resident memory after each of {shards} shards (MB): {', '.join(f'{r:.0f}' for r in rss)}; "
          f"peak of the first half {max(rss[:half]):.0f}, of the second {max(rss[half:]):.0f} MB")
    # a 500-step episode at 640x480 through the real render, JPEG and shard-writer path
    from dataclasses import replace

    from datagen import rollout
    from datagen.episode import SceneContext
    from datagen.store.parquet_sink import ShardWriter
    from datagen.world import scenegen
    from datagen.world.actions import Action, step
    from datagen.world.sim import Sim

    config = RolloutConfig(task="vln", width=640, height=480)
    ctx = SceneContext.build(scenegen.generate(scene_seed(config, 0)))
    gt, _ = plan_one(config, ctx, 0)
    nm, pose, poses = ctx.navmap(gt.embodiment.radius), gt.poses[0], []
    actions = [int(Action.TURN_LEFT)] * 499 + [int(Action.STOP)]
    for a in actions:
        poses.append(pose)
        pose, _ = step(pose, a, nm)
    plan = replace(gt, actions=actions, poses=poses, extra={})
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    with tempfile.TemporaryDirectory() as tmp:
        sim = Sim(ctx.spec, 640, 480)
        header = ShardManifest(str(shard_name(config, 0)), config.config_hash, config.to_dict(), config.task,
                               config.source, config.split, 0, (0, 1), config.seed, {})
        with ShardWriter(Path(tmp), shard_name(config, 0), header) as w:
            traj = rollout.render(sim, plan, 90)
            w.add_episode(*rollout.episode_rows(traj))
            w.finish({})
        sim.close()
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    raw = 500 * 640 * 480 * 3 / 2**20
    jpeg = sum(len(j) for j in traj.jpegs) / 2**20
    print(f"500-step episode at 640x480: peak resident {peak:.0f} MB ({peak - before:+.0f} MB over the run before "
          f"it); its JPEGs are {jpeg:.0f} MB, its raw frames would be {raw:.0f} MB: frames are encoded as they "
          f"render and only one episode of JPEGs is held")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--kills", type=int, default=10)
    ap.add_argument("--shards", type=int, default=10)
    ap.add_argument("--memory-shards", type=int, default=24)
    args = ap.parse_args()
    kill_campaign(args.kills, args.shards)
    memory(args.memory_shards)


if __name__ == "__main__":
    main()

"""`datagen rollout`: one config's shards, or every slice of a recipe."""

from __future__ import annotations

from pathlib import Path

from datagen import mix, recipe, runner
from datagen.cli.args import DEFAULTS, add_data_flags, command_line, data_settings, pos_float, pos_int, unit_float
from datagen.config import RolloutConfig
from datagen.errors import ConfigError
from datagen.executors import usable_cores
from datagen.tasks import names

# flags that shape one plain run but mean nothing beside a recipe (it decides them per slice)
_PLAIN_ONLY = {"shards": "--shards", "episodes_per_shard": "--episodes-per-shard", "expert": "--expert",
               "lowlevel_share": "--lowlevel-share"}
_RECIPE_ONLY = {"dry_run": "--dry-run", "policy": "--policy", "scale": "--scale"}
SHARDS = 2


def add(sub) -> None:
    p = sub.add_parser("rollout", help="run experts in generated apartments and write a sharded dataset",
                       description="Roll out expert episodes and write shards of Parquet (frames stored once, "
                                   "samples referencing them). Same flags and seed: the same dataset, whatever "
                                   "--workers and however the episodes are cut into shards. With --recipe, every "
                                   "slice of a dataset mix; the data flags then override the recipe's settings.")
    p.add_argument("--task", default=None, help=f"task to roll out: {', '.join(names())} (default "
                                               f"{DEFAULTS['task']}); with --recipe also all (the default there)")
    p.add_argument("--out", type=Path, default=Path("data"), help="dataset root (default ./data)")
    p.add_argument("--resume", action="store_true", help="finish an interrupted run: redo only missing shards")
    g = p.add_argument_group("a plain run (refused beside --recipe, which decides them per slice)")
    g.add_argument("--shards", type=pos_int, default=None, help=f"number of shards (default {SHARDS})")
    g.add_argument("--episodes-per-shard", type=pos_int, default=None,
                   help=f"episodes in each shard (default {DEFAULTS['episodes_per_shard']})")
    g.add_argument("--expert", default=None, help="a task's alternative expert (objectnav: shortest)")
    g.add_argument("--lowlevel-share", type=unit_float, default=None,
                   help="low-level samples ('Move forward 4 steps, then turn left 2 steps.') per nav sample, cut "
                        "from the trajectories of tasks that make them (VLN) without new frames (default the "
                        f"paper's 70k per 640k = {DEFAULTS['lowlevel_share']:.4f}; 0: none)")
    g = p.add_argument_group("recipes")
    g.add_argument("--recipe", type=Path, help="a recipe (manifests/*.toml): every slice of a dataset mix by sample "
                                               "count")
    g.add_argument("--scale", type=pos_float, default=None, help="multiply every target (e.g. 0.001; default 1)")
    g.add_argument("--dry-run", action="store_true", default=None,
                   help="print the resolved recipe, the plan, the config hashes and shard names that would run, "
                        "and estimates of frames, bytes and core-hours; make nothing")
    g.add_argument("--policy", help="the learner of the DAgger slice (overrides the recipe's)")
    add_data_flags(p)
    g = p.add_argument_group("how it runs (not part of the data)")
    g.add_argument("--workers", type=pos_int, default=None, help="worker processes (default: one per usable core)")
    g.add_argument("--executor", choices=runner.EXECUTORS, default="local",
                   help="local process pool (default) or Ray tasks (pip install 'datagen[ray]')")
    g.add_argument("--address", help="with --executor ray: the cluster address (default: start a local Ray)")
    g.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=run)


def run(args) -> int:
    if args.address and args.executor != "ray":
        raise ConfigError("--address goes with --executor ray")
    if args.recipe is not None:
        return _run_recipe(args)
    given = [flag for name, flag in _RECIPE_ONLY.items() if getattr(args, name) is not None]
    if given:
        raise ConfigError(f"{', '.join(given)} go with --recipe (for DAgger without one: datagen dagger)")
    plain = {k: getattr(args, k) for k in ("episodes_per_shard", "expert", "lowlevel_share")
             if getattr(args, k) is not None}
    config = RolloutConfig(**({"task": args.task} if args.task is not None else {}), **plain, **data_settings(args))
    report = runner.run(config, SHARDS if args.shards is None else args.shards, args.out, workers=args.workers or usable_cores(),
                        resume=args.resume, progress_bar=not args.quiet, command=command_line(),
                        executor=args.executor, address=args.address)
    print_report(args.out, report)
    return 0


def _run_recipe(args) -> int:
    refused = [flag for name, flag in _PLAIN_ONLY.items() if getattr(args, name) is not None]
    if refused:
        raise ConfigError(f"{', '.join(refused)} cannot apply beside --recipe (the recipe decides them per slice); "
                          "drop them, or run without --recipe")
    overrides = data_settings(args)
    r = recipe.load(args.recipe)
    if overrides:
        r = r.overridden(overrides)
    task = "all" if args.task is None else args.task
    scale = 1.0 if args.scale is None else args.scale
    slices = recipe.plan(r, None if task == "all" else (task,), scale, args.policy)
    if overrides:
        print("beside the recipe: " + ", ".join(f"{k} = {v!r}" for k, v in overrides.items()))
    if args.dry_run:
        print(recipe.describe(r, slices, scale))
        return 0
    mix.make(r, slices, args.out, args.workers or usable_cores(), resume=args.resume, progress=not args.quiet,
             command=command_line(), executor=args.executor, address=args.address)
    return 0


def print_report(out: Path, report) -> None:
    fps = report.frames / max(report.seconds, 1e-9)
    print(f"{out}: wrote {len(report.written)} shards, kept {len(report.skipped)} finished ones; "
          f"{report.episodes} episodes, {report.frames} frames, {report.samples} samples in {report.seconds:.1f} s "
          f"({fps:.0f} frames/s)")
    if any(report.dropped.values()):
        print(f"  dropped episodes: {report.dropped}")
    print(f"  shards: {out / 'shards'}; dataset manifest: {out / 'manifest.json'}")
    shards = report.written or report.skipped
    if shards:
        print(f"  look at it: python -c \"import pyarrow.parquet as pq; print(pq.read_table("
              f"'{out}/shards/{shards[0]}/samples.parquet', columns=['sample_id', 'instruction', 'actions'])"
              f".slice(0, 3).to_pylist())\"")

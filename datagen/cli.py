"""The `datagen` command: parse, call, print. No logic lives here.

Every user error raises `DatagenError`; `main` prints it as one line and exits 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from datagen.errors import ConfigError, DatagenError


class _Parser(argparse.ArgumentParser):
    """argparse that reports a bad flag as one line and exit code 2 (no usage dump)."""

    def error(self, message: str):
        raise ConfigError(f"{self.prog}: {message} (see `{self.prog} --help`)")


def _nonneg_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if not 0 <= v < 2**63:
        raise argparse.ArgumentTypeError(f"must be within 0 and 2**63, got {v}")
    return v


def _pos_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not v > 0 or v == float("inf"):
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return v


def _unit_float(text: str) -> float:
    v = _pos_float(text) if text.strip() not in ("0", "0.0") else 0.0
    if v > 1.0:
        raise argparse.ArgumentTypeError(f"must be within 0-1, got {text}")
    return v


def _pos_int(text: str) -> int:
    v = _nonneg_int(text)
    if v == 0:
        raise argparse.ArgumentTypeError("must be >= 1")
    return v


# -- datagen scenes ---------------------------------------------------------------------
def _add_scenes(sub) -> None:
    p = sub.add_parser("scenes", help="generate (or load) a scene and write its MJCF, a map and views",
                       description="Write scene.xml, scene.json, a top-down map.png (rooms, doors, furniture, "
                                   "navigable area) and egocentric view_<k>.png images of one apartment.")
    p.add_argument("--seed", type=_nonneg_int, default=0, help="scene seed (default 0)")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--views", type=_nonneg_int, default=4, help="number of rendered views, one per room (default 4)")
    p.add_argument("--width", type=_pos_int, default=640)
    p.add_argument("--height", type=_pos_int, default=480)
    p.add_argument("--radius", type=float, default=0.3, help="robot radius for the navigable area (m)")
    p.add_argument("--scene", type=Path, help="a user MJCF file instead of a generated scene (needs --annotation)")
    p.add_argument("--annotation", type=Path, help="JSON annotation of --scene (rooms, objects)")
    p.set_defaults(run=_run_scenes)


def _run_scenes(args) -> int:
    from datagen.world import annotation, preview, scenegen
    from datagen.world.sim import check_resolution

    check_resolution(args.width, args.height)
    if args.scene is not None or args.annotation is not None:
        if args.scene is None or args.annotation is None:
            raise ConfigError("--scene and --annotation go together: a user MJCF needs its JSON annotation")
        spec = annotation.load(args.scene, args.annotation)
    else:
        spec = scenegen.generate(args.seed, max_radius=max(args.radius, 0.3))
    _writable_dir(args.out)
    paths = preview.write_preview(spec, args.out, radius=args.radius, views=args.views, width=args.width,
                                  height=args.height)
    cats = sorted({o.category for o in spec.objects} - {"door"})
    print(f"scene {spec.seed if spec.seed is not None else spec.source}: {len(spec.rooms)} rooms "
          f"({', '.join(r.type for r in spec.rooms)}), {len(spec.doors)} doors, {len(spec.objects)} objects")
    print(f"  categories: {', '.join(cats)}")
    for path in paths:
        print(f"  wrote {path}")
    return 0


def _writable_dir(path: Path) -> None:
    import os

    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"cannot create output directory {path}: {e.strerror}; choose another --out") from None
    if not os.access(path, os.W_OK):
        raise ConfigError(f"output directory {path} is not writable; choose another --out")


# -- datagen rollout --------------------------------------------------------------------
def _add_rollout(sub) -> None:
    from datagen.tasks import TASKS

    p = sub.add_parser("rollout", help="run experts in generated apartments and write a sharded dataset",
                       description="Roll out expert episodes and write shards of Parquet (frames stored once, "
                                   "samples referencing them). Same flags and seed: the same dataset, whatever "
                                   "--workers and however the episodes are cut into shards.")
    p.add_argument("--task", default=None, help=f"task to roll out: {', '.join(TASKS)} (default vln); with --recipe "
                                               "also all (the default there)")
    p.add_argument("--recipe", type=Path, help="a recipe (manifests/*.toml): every slice of a dataset mix by "
                                                "sample count; the flags below that it sets are ignored")
    p.add_argument("--scale", type=_pos_float, default=1.0, help="with --recipe: multiply every target (e.g. 0.001)")
    p.add_argument("--dry-run", action="store_true", help="with --recipe: print the resolved recipe, the plan and "
                                                          "estimates of frames, bytes and core-hours; make nothing")
    p.add_argument("--policy", help="with --recipe: the learner of the DAgger slice (overrides the recipe's)")
    p.add_argument("--executor", choices=["local", "ray"], default="local",
                   help="local process pool (default) or Ray tasks (pip install 'datagen[ray]')")
    p.add_argument("--address", help="with --executor ray: the cluster address (default: start a local Ray)")
    p.add_argument("--shards", type=_pos_int, default=2, help="number of shards (default 2)")
    p.add_argument("--episodes-per-shard", type=_pos_int, default=8, help="episodes in each shard (default 8)")
    p.add_argument("--split", default="train", help="train | val | test: disjoint scene ranges (default train)")
    p.add_argument("--out", type=Path, default=Path("data"), help="dataset root (default ./data)")
    p.add_argument("--workers", type=_pos_int, default=None, help="worker processes (default: one per usable core)")
    p.add_argument("--seed", type=_nonneg_int, default=0, help="run seed (default 0)")
    p.add_argument("--width", type=_pos_int, default=224, help="frame width in pixels (default 224)")
    p.add_argument("--height", type=_pos_int, default=224, help="frame height in pixels (default 224)")
    p.add_argument("--max-steps", type=_pos_int, default=500, help="step limit of an episode (default 500)")
    p.add_argument("--episodes-per-scene", type=_pos_int, default=8, help="consecutive episodes sharing a scene")
    p.add_argument("--expert", default="default", help="a task's alternative expert (objectnav: shortest)")
    p.add_argument("--lowlevel-share", type=_unit_float, default=70 / 640,
                   help="VLN: low-level samples ('Move forward 4 steps, then turn left 2 steps.') per nav sample, "
                        "cut from the trajectories without new frames (default the paper's 70k per 640k; 0: none)")
    p.add_argument("--mcap", action="store_true", help="also write episodes.mcap per shard (opens in Foxglove; "
                                                       "stores every JPEG a second time)")
    p.add_argument("--resume", action="store_true", help="finish an interrupted run: redo only missing shards")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=_run_rollout)


def _run_rollout(args) -> int:
    from datagen import runner
    from datagen.config import RolloutConfig

    if args.recipe is not None:
        return _run_recipe(args)
    if args.dry_run or args.policy:
        raise ConfigError("--dry-run and --policy go with --recipe (for DAgger without one: datagen dagger)")
    config = RolloutConfig(task="vln" if args.task is None else args.task, split=args.split, seed=args.seed,
                           episodes_per_shard=args.episodes_per_shard,
                           episodes_per_scene=args.episodes_per_scene, width=args.width, height=args.height,
                           max_steps=args.max_steps, mcap=args.mcap, expert=args.expert,
                           lowlevel_share=args.lowlevel_share)
    workers = args.workers or runner.usable_cores()
    report = runner.run(config, args.shards, args.out, workers=workers, resume=args.resume,
                        progress_bar=not args.quiet, command="datagen " + " ".join(sys.argv[1:]),
                        executor=args.executor, address=args.address)
    _report(args, report)
    return 0


def _run_recipe(args) -> int:
    from datagen import dagger, recipe, runner

    r = recipe.load(args.recipe)
    task = "all" if args.task is None else args.task
    slices = recipe.plan(r, recipe.TASKS if task == "all" else (task,), args.scale, args.policy)
    if args.dry_run:
        print(recipe.describe(r, slices, args.scale))
        return 0
    workers = args.workers or runner.usable_cores()
    command = "datagen " + " ".join(sys.argv[1:])
    for s in slices:
        print(f"{s.task} {s.kind}: {s.episodes} episodes in {s.shards} shard(s)"
              + (f" x {s.rounds} rounds" if s.kind == "dagger" else ""))
        if s.kind == "dagger":
            c = s.config
            dagger.run_rounds(c.policy, args.out, c.task, s.rounds, s.shards, c.episodes_per_shard, c.width, c.height,
                              c.beta_p, c.seed, workers, c.max_steps, eval_episodes=r.dagger_eval_episodes,
                              resume=args.resume, progress=not args.quiet, command=command)
        else:
            report = runner.run(s.config, s.shards, args.out, workers=workers, resume=args.resume,
                                progress_bar=not args.quiet, command=command, executor=args.executor,
                                address=args.address)
            _report(args, report)
    return 0


def _report(args, report) -> None:
    fps = report.frames / max(report.seconds, 1e-9)
    print(f"{args.out}: wrote {len(report.written)} shards, kept {len(report.skipped)} finished ones; "
          f"{report.episodes} episodes, {report.frames} frames, {report.samples} samples in {report.seconds:.1f} s "
          f"({fps:.0f} frames/s)")
    if any(report.dropped.values()):
        print(f"  dropped episodes: {report.dropped}")
    print(f"  shards: {args.out / 'shards'}; dataset manifest: {args.out / 'manifest.json'}")
    shards = report.written or report.skipped
    if shards:
        print(f"  look at it: python -c \"import pyarrow.parquet as pq; print(pq.read_table("
              f"'{args.out}/shards/{shards[0]}/samples.parquet', columns=['sample_id', 'instruction', 'actions'])"
              f".slice(0, 3).to_pylist())\"")


# -- datagen validate / view -------------------------------------------------------------
def _add_validate(sub) -> None:
    p = sub.add_parser("validate", help="check every shard of a dataset: manifests, sha256s, rows, frames, JPEGs",
                       description="Check every shard: manifest, schema version, file sizes and sha256, row counts, "
                                   "that every sample points at frames that exist and that every JPEG decodes. "
                                   "Exits 1 and names the shard, file and fault on any problem.")
    _dataset_arg(p)
    p.add_argument("--no-decode", action="store_true", help="skip decoding every JPEG (faster)")
    p.set_defaults(run=_run_validate)


def _run_validate(args) -> int:
    from datagen.store.validate import validate

    report = validate(args.dir, decode=not args.no_decode)
    for fault in report.faults:
        print(f"FAULT {fault}")
    verdict = "ok" if report.ok else f"{len(report.faults)} fault(s)"
    print(f"{args.dir}: {report.shards} shards, {report.episodes} episodes, {report.frames} frames, "
          f"{report.samples} samples: {verdict}")
    return 0 if report.ok else 1


def _add_view(sub) -> None:
    p = sub.add_parser("view", help="write one episode as an mp4 with its instruction and actions drawn on it")
    _dataset_arg(p)
    p.add_argument("--episode", required=True, help="episode id (see episodes.parquet)")
    p.add_argument("--out", type=Path, required=True, help="output .mp4")
    p.add_argument("--fps", type=_pos_int, default=4)
    p.set_defaults(run=_run_view)


def _run_view(args) -> int:
    from datagen.view import write_episode_video

    print(f"wrote {write_episode_video(args.dir, args.episode, args.out, args.fps)}")
    return 0


def _add_export(sub) -> None:
    p = sub.add_parser("export", help="write a dataset in another format (mcap, uninavid)",
                       description="Export a dataset: --format mcap writes one Foxglove-ready MCAP per shard; "
                                   "--format uninavid writes the Uni-NaVid/NaVid trainer's JSON list and one H.264 "
                                   "mp4 (fps 1) per sample (it grows as the square of episode length: try --dry-run).")
    _dataset_arg(p)
    p.add_argument("--format", required=True, choices=["mcap", "uninavid"], help="output format")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--episodes", nargs="*", help="mcap: only these episode ids")
    p.add_argument("--instructions", choices=["original", "augmented"], default="original",
                   help="uninavid: the generated text, or one augmented variant per episode (datagen augment)")
    p.add_argument("--balance", action="store_true",
                   help="uninavid: duplicate records toward forward:left:right:stop = 3.5:2:2:1.5")
    p.add_argument("--dry-run", action="store_true", help="uninavid: print records and bytes, write nothing")
    p.set_defaults(run=_run_export)


def _run_export(args) -> int:
    from datagen.export.mcap import export_mcap

    if args.format == "uninavid":
        from datagen.export.uninavid import export

        export(args.dir, args.out, args.instructions, args.balance, args.dry_run)
        return 0

    for path in export_mcap(args.dir, args.out, args.episodes):
        print(f"wrote {path}")
    return 0


def _add_stats(sub) -> None:
    p = sub.add_parser("stats", help="what a dataset holds: mix, lengths, label balance, expert quality, language",
                       description="Summarize a dataset from its Parquet columns (no JPEG is decoded).")
    _dataset_arg(p)
    p.add_argument("--json", type=Path, help="write every figure as JSON")
    p.add_argument("--plots", type=Path, help="write PNG plots into this directory (needs matplotlib)")
    p.add_argument("--markdown", type=Path, help="write a one-page report embedding the plots")
    p.set_defaults(run=_run_stats)


def _run_stats(args) -> int:
    import json

    from datagen import stats

    s = stats.compute(args.dir)
    print(stats.render_table(s))
    plots = stats.write_plots(s, args.plots) if args.plots else []
    for p in plots:
        print(f"wrote {p}")
    if args.json:
        args.json.write_text(json.dumps(s, indent=1, default=str) + "\n")
        print(f"wrote {args.json}")
    if args.markdown:
        stats.write_markdown(s, args.markdown, plots)
        print(f"wrote {args.markdown}")
    return 0


# -- datagen dagger / eval / train-baseline ------------------------------------------------
_POLICY_HELP = ("http://host:port/... (a policy server, docs/policy-server.md), package.module:factory "
                "(an in-process policy), a baseline checkpoint .npz, or expert")


def _policy_args(p) -> None:
    """What `dagger` and `eval` share: the policy and the episodes it drives in."""
    p.add_argument("--policy", required=True, help=_POLICY_HELP)
    p.add_argument("--task", default="vln", help="task (vln)")
    p.add_argument("--width", type=_pos_int, default=224)
    p.add_argument("--height", type=_pos_int, default=224)
    p.add_argument("--max-steps", type=_pos_int, default=500)
    p.add_argument("--seed", type=_nonneg_int, default=0)
    p.add_argument("--policy-timeout", type=_pos_float, default=10.0, help="seconds per policy-server request")


def _add_dagger(sub) -> None:
    p = sub.add_parser("dagger", help="roll out with a learner in the loop; the expert labels every step",
                       description="DAgger: each round the learner drives in the training scenes while the expert "
                                   "relabels every visited state with its next 4 actions; the expert takes a step "
                                   "with probability beta = p ** round, and whenever the learner is lost. Shards "
                                   "get source dagger-r<k>; the learner is scored on val after each round.")
    _policy_args(p)
    p.add_argument("--rounds", type=_pos_int, default=1, help="DAgger rounds (default 1)")
    p.add_argument("--shards", type=_pos_int, default=2, help="shards per round (default 2)")
    p.add_argument("--episodes-per-shard", type=_pos_int, default=8)
    p.add_argument("--beta-p", type=_unit_float, default=0.75, help="beta = p ** round (default 0.75)")
    p.add_argument("--train-baseline", action="store_true", help="refit the baseline between rounds on all data so far")
    p.add_argument("--eval-episodes", type=_nonneg_int, default=10, help="val episodes scored after each round (0: none)")
    p.add_argument("--out", type=Path, default=Path("data"), help="dataset root (default ./data)")
    p.add_argument("--workers", type=_pos_int, default=1, help="worker processes (default 1: a GPU policy server "
                                                               "is usually the bottleneck)")
    p.add_argument("--resume", action="store_true", help="finish an interrupted run")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=_run_dagger)


def _run_dagger(args) -> int:
    from datagen import dagger

    dagger.run_rounds(args.policy, args.out, args.task, args.rounds, args.shards, args.episodes_per_shard,
                      args.width, args.height, args.beta_p, args.seed, args.workers, args.max_steps,
                      args.train_baseline, args.eval_episodes, args.policy_timeout, args.resume, not args.quiet,
                      command="datagen " + " ".join(sys.argv[1:]))
    print(f"{args.out}: DAgger rounds recorded in {args.out / 'manifest.json'} (key \"dagger\")")
    return 0


def _add_eval(sub) -> None:
    p = sub.add_parser("eval", help="score a policy alone on held-out episodes: SR, OS, SPL, NE, TL",
                       description="Run the policy alone (beta 0, no expert takeover) on episodes of a split "
                                   "and print SR, OS (oracle success), SPL, NE (navigation error, m), TL "
                                   "(trajectory length, m).")
    _policy_args(p)
    p.add_argument("--split", default="val", help="train | val | test (default val)")
    p.add_argument("--episodes", type=_pos_int, default=20)
    p.add_argument("--json", type=Path, help="also write the figures as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=_run_eval)


def _run_eval(args) -> int:
    import json

    from datagen import dagger

    result = dagger.evaluate(args.policy, args.task, args.split, args.episodes, args.seed, args.width, args.height,
                             args.max_steps, args.policy_timeout, progress=not args.quiet)
    print(f"{args.policy} on {args.task}/{args.split}:")
    print(dagger.table(result))
    if any(result["dropped"].values()):
        print(f"  dropped episodes: {result['dropped']}")
    if args.json:
        args.json.write_text(json.dumps(result, indent=1) + "\n")
        print(f"wrote {args.json}")
    return 0


def _add_train_baseline(sub) -> None:
    p = sub.add_parser("train-baseline", help="fit datagen's small numpy baseline policy on datasets",
                       description="Fit the baseline learner (8x8 frame, hashed instruction words, previous action "
                                   "-> next 4 actions; ridge regression) on every nav sample and save a checkpoint "
                                   "for --policy.")
    p.add_argument("dirs", nargs="*", type=Path, default=[Path("data")], help="dataset roots (default ./data)")
    p.add_argument("--out", type=Path, required=True, help="checkpoint file (.npz)")
    p.add_argument("--task", default="vln", help="train on this task's samples (default vln)")
    p.set_defaults(run=_run_train_baseline)


def _run_train_baseline(args) -> int:
    from datagen.policies.baseline import train

    if args.out.suffix != ".npz":
        raise ConfigError(f"--out {args.out}: a baseline checkpoint is an .npz file")
    policy = train(args.dirs, args.task, progress=True)
    path = policy.save(args.out)
    print(f"wrote {path}: {policy.meta['samples']} samples from {policy.meta['episodes']} episodes, "
          f"first-action train accuracy {policy.meta['first_action_train_accuracy']:.3f}")
    return 0


# -- datagen augment -------------------------------------------------------------------------
def _add_augment(sub) -> None:
    p = sub.add_parser("augment", help="rephrase every instruction K ways, and/or add low-level samples (overlays)",
                       description="Write overlays beside each finished shard (its files are never rewritten): "
                                   "K checked rephrasings of every episode's instruction (--backend lexicon, offline "
                                   "and deterministic; or llm, an OpenAI-compatible endpoint), and with --lowlevel "
                                   "the low-level samples of VLN shards rolled out without them.")
    _dataset_arg(p)
    p.add_argument("--backend", choices=["lexicon", "llm"], default="lexicon", help="rephraser (default lexicon)")
    p.add_argument("--variants", type=_pos_int, default=3, help="accepted variants wanted per episode (default 3)")
    p.add_argument("--seed", type=_nonneg_int, default=0)
    p.add_argument("--lowlevel", action="store_true", help="also cut low-level windows where a VLN shard has none")
    p.add_argument("--lowlevel-share", type=_pos_float, default=70 / 640,
                   help="low-level samples per VLN sample (default the paper's 70k per 640k)")
    p.add_argument("--no-variants", action="store_true", help="only --lowlevel, no rephrasing")
    p.add_argument("--llm-config", type=Path, help="JSON with base_url, model, api_key (else DATAGEN_LLM_* variables)")
    p.add_argument("--cache", type=Path, help="LLM answer cache (default DIR/.cache/llm)")
    p.set_defaults(run=_run_augment)


def _run_augment(args) -> int:
    from datagen import augment, runner

    llm = None
    if args.backend == "llm" and not args.no_variants:
        from datagen.language.llm import LlmConfig, LlmRephraser

        llm = LlmRephraser(LlmConfig.load(args.llm_config), args.cache or args.dir / ".cache" / "llm")
    augment.shard_dirs(args.dir)  # no dataset there: say so before taking a lock in it
    with runner.OutputLock(args.dir):
        if args.lowlevel:
            c = augment.lowlevel_overlays(args.dir, args.lowlevel_share)
            print(f"{args.dir}: low-level: {c.get('samples', 0)} samples from {c.get('windows', 0)} windows "
                  f"in {c.get('shards', 0)} shards")
        if not args.no_variants:
            r = augment.variants(args.dir, args.variants, args.backend, args.seed, llm)
            c = r["counts"]
            full = c.get("episodes_with_all_variants", 0) / max(c.get("episodes", 0), 1)
            print(f"{args.dir}: {c.get('accepted', 0)} variants for {c.get('episodes', 0)} episodes "
                  f"({full:.0%} with all {args.variants}); rejected: {r['rejected'] or 'none'}"
                  + (f"; LLM requests {llm.requests}, lexicon fallbacks {c.get('lexicon_fallback', 0)}" if llm else ""))
    return 0


def _dataset_arg(p) -> None:
    p.add_argument("dir", nargs="?", type=Path, default=Path("data"), help="dataset root (default ./data)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="datagen", description="Dataset factory for video vision-language-action navigation "
                                                 "models (Uni-NaVid style) on MuJoCo.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    _add_scenes(sub)
    _add_rollout(sub)
    _add_validate(sub)
    _add_view(sub)
    _add_export(sub)
    _add_stats(sub)
    _add_augment(sub)
    _add_dagger(sub)
    _add_eval(sub)
    _add_train_baseline(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv_used = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if not getattr(args, "run", None):
            parser.print_help()
            return 2
        return int(args.run(args) or 0)
    except DatagenError as e:
        print(f"datagen: error: {e}", file=sys.stderr)
        return e.exit_code
    except KeyboardInterrupt:
        resumable = bool(argv_used) and argv_used[0] in ("rollout", "dagger")
        hint = ""
        if resumable:
            args = [a for a in argv_used if a != "--resume"]
            hint = f"; finished shards are kept, half-written ones removed. Resume with: datagen {' '.join(args)} --resume"
        print(f"datagen: interrupted{hint}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

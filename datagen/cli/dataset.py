"""The commands that read a dataset: validate, view, export, stats, and augment (which adds
overlays beside finished shards, never rewriting them)."""

from __future__ import annotations

import json
from pathlib import Path

from datagen import augment, stats
from datagen.cli.args import dataset_arg, nonneg_int, pos_float, pos_int
from datagen.export.mcap import export_mcap
from datagen.export.uninavid import export as export_uninavid
from datagen.language.llm import LlmConfig, LlmRephraser
from datagen.language.lowlevel import PAPER_SHARE
from datagen.store.lock import OutputLock
from datagen.store.manifest import shard_dirs
from datagen.progress import bar as progress_bar
from datagen.store.validate import validate
from datagen.view import write_episode_video


def add_validate(sub) -> None:
    p = sub.add_parser("validate", help="check every shard of a dataset: manifests, sha256s, rows, frames, JPEGs",
                       description="Check every shard: manifest, schema version, file sizes and sha256, row counts, "
                                   "that every sample points at frames that exist and that every JPEG decodes. "
                                   "Exits 1 and names the shard, file and fault on any problem.")
    dataset_arg(p)
    p.add_argument("--no-decode", action="store_true", help="skip decoding every JPEG (faster)")
    p.add_argument("--quiet", action="store_true", help="no progress")
    p.set_defaults(run=run_validate)


def run_validate(args) -> int:
    with _ShardBar(args, "validated") as bar:
        report = validate(args.dir, decode=not args.no_decode, progress=bar)
    for fault in report.faults:
        print(f"FAULT {fault}")
    verdict = "ok" if report.ok else f"{len(report.faults)} fault(s)"
    print(f"{args.dir}: {report.shards} shards, {report.episodes} episodes, {report.frames} frames, "
          f"{report.samples} samples: {verdict}")
    return 0 if report.ok else 1


def add_view(sub) -> None:
    p = sub.add_parser("view", help="write one episode as an mp4 with its instruction and actions drawn on it")
    dataset_arg(p)
    p.add_argument("--episode", required=True, help="episode id (see episodes.parquet)")
    p.add_argument("--out", type=Path, required=True, help="output .mp4")
    p.add_argument("--fps", type=pos_int, default=4)
    p.set_defaults(run=run_view)


def run_view(args) -> int:
    print(f"wrote {write_episode_video(args.dir, args.episode, args.out, args.fps)}")
    return 0


def add_export(sub) -> None:
    p = sub.add_parser("export", help="write a dataset in another format (mcap, uninavid)",
                       description="Export a dataset: --format mcap writes one Foxglove-ready MCAP per shard; "
                                   "--format uninavid writes the Uni-NaVid/NaVid trainer's JSON list and one H.264 "
                                   "mp4 (fps 1) per sample (it grows as the square of episode length: try --dry-run).")
    dataset_arg(p)
    p.add_argument("--format", required=True, choices=["mcap", "uninavid"], help="output format")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--episodes", nargs="*", help="mcap: only these episode ids")
    p.add_argument("--instructions", choices=["original", "augmented"], default="original",
                   help="uninavid: the generated text, or one augmented variant per episode (datagen augment)")
    p.add_argument("--balance", action="store_true",
                   help="uninavid: duplicate records toward forward:left:right:stop = 3.5:2:2:1.5")
    p.add_argument("--dry-run", action="store_true", help="uninavid: print records and bytes, write nothing")
    p.add_argument("--quiet", action="store_true", help="no progress")
    p.set_defaults(run=run_export)


def run_export(args) -> int:
    if args.format == "uninavid":
        with _ShardBar(args, "exported") as bar:
            export_uninavid(args.dir, args.out, args.instructions, args.balance, args.dry_run, progress=bar)
        return 0
    with _ShardBar(args, "exported") as bar:
        paths = export_mcap(args.dir, args.out, args.episodes, progress=bar)
    for path in paths:
        print(f"wrote {path}")
    return 0


def add_stats(sub) -> None:
    p = sub.add_parser("stats", help="what a dataset holds: mix, lengths, label balance, expert quality, language",
                       description="Summarize a dataset from its Parquet columns (no JPEG is decoded).")
    dataset_arg(p)
    p.add_argument("--json", type=Path, help="write every figure as JSON")
    p.add_argument("--plots", type=Path, help="write PNG plots into this directory (needs matplotlib)")
    p.add_argument("--markdown", type=Path, help="write a one-page report embedding the plots")
    p.add_argument("--quiet", action="store_true", help="no progress")
    p.set_defaults(run=run_stats)


def run_stats(args) -> int:
    with _ShardBar(args, "read") as bar:
        s = stats.compute(args.dir, progress=bar)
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


def add_augment(sub) -> None:
    p = sub.add_parser("augment", help="rephrase every instruction K ways, and/or add low-level samples (overlays)",
                       description="Write overlays beside each finished shard (its files are never rewritten): "
                                   "K checked rephrasings of every episode's instruction (--backend lexicon, offline "
                                   "and deterministic; or llm, an OpenAI-compatible endpoint), and with --lowlevel "
                                   "the low-level samples of VLN shards rolled out without them.")
    dataset_arg(p)
    p.add_argument("--backend", choices=["lexicon", "llm"], default="lexicon", help="rephraser (default lexicon)")
    p.add_argument("--variants", type=pos_int, default=3, help="accepted variants wanted per episode (default 3)")
    p.add_argument("--seed", type=nonneg_int, default=0)
    p.add_argument("--lowlevel", action="store_true", help="also cut low-level windows where a VLN shard has none")
    p.add_argument("--lowlevel-share", type=pos_float, default=PAPER_SHARE,
                   help="low-level samples per VLN sample (default the paper's 70k per 640k)")
    p.add_argument("--no-variants", action="store_true", help="only --lowlevel, no rephrasing")
    p.add_argument("--llm-config", type=Path, help="JSON with base_url, model, api_key (else DATAGEN_LLM_* variables)")
    p.add_argument("--cache", type=Path, help="LLM answer cache (default DIR/.cache/llm)")
    p.add_argument("--quiet", action="store_true", help="no progress")
    p.set_defaults(run=run_augment)


def run_augment(args) -> int:
    llm = None
    if args.backend == "llm" and not args.no_variants:
        llm = LlmRephraser(LlmConfig.load(args.llm_config), args.cache or args.dir / ".cache" / "llm")
    shard_dirs(args.dir)  # no dataset there: say so before taking a lock in it
    with OutputLock(args.dir):
        if args.lowlevel:
            with _ShardBar(args, "low-level") as bar:
                c = augment.lowlevel_overlays(args.dir, args.lowlevel_share, progress=bar)
            print(f"{args.dir}: low-level: {c.get('samples', 0)} samples from {c.get('windows', 0)} windows "
                  f"in {c.get('shards', 0)} shards")
        if not args.no_variants:
            with _ShardBar(args, "rephrased") as bar:
                r = augment.variants(args.dir, args.variants, args.backend, args.seed, llm, progress=bar)
            c = r["counts"]
            full = c.get("episodes_with_all_variants", 0) / max(c.get("episodes", 0), 1)
            print(f"{args.dir}: {c.get('accepted', 0)} variants for {c.get('episodes', 0)} episodes "
                  f"({full:.0%} with all {args.variants}); rejected: {r['rejected'] or 'none'}"
                  + (f"; LLM requests {llm.requests}, lexicon fallbacks {c.get('lexicon_fallback', 0)}" if llm else ""))
    return 0


class _ShardBar:
    """A progress bar over a dataset's shards, handed to the library as `progress(shard)`."""

    def __init__(self, args, desc: str):
        total = len(shard_dirs(args.dir)) if (args.dir / "shards").is_dir() else None
        self.bar = progress_bar(total, f"shards {desc}", unit="shard", enabled=not args.quiet)

    def __enter__(self):
        return lambda _shard: self.bar.update(1)

    def __exit__(self, *exc):
        self.bar.close()

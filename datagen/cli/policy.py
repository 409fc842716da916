"""`datagen dagger`, `datagen eval` and `datagen train-baseline`: a learner in the loop."""

from __future__ import annotations

import json
from pathlib import Path

from datagen import dagger
from datagen.cli.args import DEFAULTS, add_data_flags, command_line, data_settings, nonneg_int, pos_float, pos_int, \
    unit_float
from datagen.config import RolloutConfig
from datagen.errors import ConfigError
from datagen.evaluate import evaluate, table
from datagen.policies.baseline import train
from datagen.tasks import get_task

_POLICY_HELP = ("http://host:port/... (a policy server, docs/policy-server.md), package.module:factory "
                "(an in-process policy), a baseline checkpoint .npz, expert, or (dagger) baseline: datagen's "
                "baseline trained in the run on the task's ground truth under --out")


def _policy_args(p, split_default: str) -> None:
    """What `dagger` and `eval` share: the policy and the episodes it drives in."""
    p.add_argument("--policy", required=True, help=_POLICY_HELP)
    p.add_argument("--task", default=DEFAULTS["task"], help=f"a task with a relabeler (default {DEFAULTS['task']})")
    p.add_argument("--policy-timeout", type=pos_float, default=DEFAULTS["policy_timeout_s"],
                   help=f"seconds per policy-server request (default {DEFAULTS['policy_timeout_s']:g})")
    add_data_flags(p, {"split": split_default})


def _config(args, split_default: str, **extra) -> RolloutConfig:
    settings = {"split": split_default} | data_settings(args)
    return RolloutConfig(task=args.task, policy_timeout_s=args.policy_timeout, **settings, **extra)


def add_dagger(sub) -> None:
    p = sub.add_parser("dagger", help="roll out with a learner in the loop; the expert labels every step",
                       description="DAgger: each round the learner drives in the training scenes while the expert "
                                   "relabels every visited state with its next 4 actions; the expert takes a step "
                                   "with probability beta = p ** round, and whenever the learner is lost. Shards "
                                   "get source dagger-r<k>; the learner is scored on val after each round.")
    _policy_args(p, "train")
    p.add_argument("--rounds", type=pos_int, default=1, help="DAgger rounds (default 1)")
    p.add_argument("--shards", type=pos_int, default=2, help="shards per round (default 2)")
    p.add_argument("--episodes-per-shard", type=pos_int, default=DEFAULTS["episodes_per_shard"],
                   help=f"episodes in each shard (default {DEFAULTS['episodes_per_shard']})")
    p.add_argument("--beta-p", type=unit_float, default=DEFAULTS["beta_p"],
                   help=f"beta = p ** round (default {DEFAULTS['beta_p']})")
    p.add_argument("--train-baseline", action="store_true",
                   help="from round 2 on, the learner is datagen's baseline refit on the task's ground truth under "
                        "--out and the rounds before (--policy baseline does so from round 1)")
    p.add_argument("--eval-episodes", type=nonneg_int, default=10, help="val episodes scored after each round (0: none)")
    p.add_argument("--out", type=Path, default=Path("data"), help="dataset root (default ./data)")
    p.add_argument("--workers", type=pos_int, default=1, help="worker processes (default 1: a GPU policy server "
                                                               "is usually the bottleneck)")
    p.add_argument("--resume", action="store_true", help="finish an interrupted run")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=run_dagger)


def run_dagger(args) -> int:
    config = _config(args, "train", episodes_per_shard=args.episodes_per_shard, beta_p=args.beta_p)
    dagger.run_rounds(config, args.policy, args.out, args.rounds, args.shards, args.workers, args.train_baseline,
                      args.eval_episodes, args.resume, not args.quiet, command=command_line())
    print(f"{args.out}: DAgger rounds recorded in {args.out / 'manifest.json'} (key \"dagger\")")
    return 0


def add_eval(sub) -> None:
    p = sub.add_parser("eval", help="score a policy alone on held-out episodes: SR, OS, SPL, NE, TL",
                       description="Run the policy alone (beta 0, no expert takeover) on episodes of a split "
                                   "and print SR, OS (oracle success), SPL, NE (navigation error, m), TL "
                                   "(trajectory length, m).")
    _policy_args(p, "val")
    p.add_argument("--episodes", type=pos_int, default=20)
    p.add_argument("--json", type=Path, help="also write the figures as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=run_eval)


def run_eval(args) -> int:
    config = _config(args, "val")
    if not get_task(config.task).has_relabeler:
        raise ConfigError(f"datagen eval scores tasks with a relabeler; --task {config.task} has none yet")
    result = evaluate(args.policy, config, args.episodes, progress=not args.quiet)
    print(f"{args.policy} on {args.task}/{config.split}:")
    print(table(result))
    if any(result["dropped"].values()):
        print(f"  dropped episodes: {result['dropped']}")
    if args.json:
        args.json.write_text(json.dumps(result, indent=1) + "\n")
        print(f"wrote {args.json}")
    return 0


def add_train_baseline(sub) -> None:
    p = sub.add_parser("train-baseline", help="fit datagen's small numpy baseline policy on datasets",
                       description="Fit the baseline learner (8x8 frame, hashed instruction words, previous action "
                                   "-> next 4 actions; ridge regression) on every nav sample and save a checkpoint "
                                   "for --policy.")
    p.add_argument("dirs", nargs="*", type=Path, default=[Path("data")], help="dataset roots (default ./data)")
    p.add_argument("--out", type=Path, required=True, help="checkpoint file (.npz)")
    p.add_argument("--task", default=DEFAULTS["task"], help=f"train on this task's samples (default {DEFAULTS['task']})")
    p.set_defaults(run=run_train_baseline)


def run_train_baseline(args) -> int:
    if args.out.suffix != ".npz":
        raise ConfigError(f"--out {args.out}: a baseline checkpoint is an .npz file")
    policy = train(args.dirs, args.task, progress=True)
    path = policy.save(args.out)
    print(f"wrote {path}: {policy.meta['samples']} samples from {policy.meta['episodes']} episodes, "
          f"first-action train accuracy {policy.meta['first_action_train_accuracy']:.3f}")
    return 0

"""The `datagen` command: parse, call, print. No logic lives here; each command's wiring is
in a module of its own.

Every user error raises `DatagenError`; `main` prints it as one line and exits 2.
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys

from datagen import __version__
from datagen.cli import dataset, policy, rollout, scenes
from datagen.errors import ConfigError, DatagenError

RESUMABLE = ("rollout", "dagger")


class _Parser(argparse.ArgumentParser):
    """argparse that reports a bad flag as one line and exit code 2 (no usage dump)."""

    def error(self, message: str):
        raise ConfigError(f"{message} (see `{self.prog} --help`)")  # main adds the one "datagen:" prefix


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="datagen", description="Dataset factory for video vision-language-action navigation "
                                                 "models (Uni-NaVid style) on MuJoCo.")
    parser.add_argument("--version", action="version", version=f"datagen {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    scenes.add(sub)
    rollout.add(sub)
    dataset.add_validate(sub)
    dataset.add_view(sub)
    dataset.add_export(sub)
    dataset.add_stats(sub)
    dataset.add_augment(sub)
    policy.add_dagger(sub)
    policy.add_eval(sub)
    policy.add_train_baseline(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv_used = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if not getattr(args, "run", None):
            parser.print_help()
            return 2
        code = int(args.run(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, inside the handler, not at interpreter exit
        return code
    except SystemExit as e:  # --help, --version
        return int(e.code or 0) if not isinstance(e.code, str) else 2
    except BrokenPipeError:  # the reader went away (`datagen ... | head -1`): leave quietly, as Unix tools do
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except DatagenError as e:
        print(f"datagen: error: {e}", file=sys.stderr)
        return e.exit_code
    except KeyboardInterrupt:
        hint = ""
        if argv_used and argv_used[0] in RESUMABLE:
            args = [a for a in argv_used if a != "--resume"]
            hint = (f"; finished shards are kept, half-written ones removed. Resume with: "
                    f"{shlex.join(['datagen', *args, '--resume'])}")
        print(f"datagen: interrupted{hint}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

"""What the commands share: argument types that fail as one line, the data-shaping flags and
their defaults (read from `RolloutConfig`, written nowhere else), and small helpers."""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from pathlib import Path

from datagen.config import DATA_FLAGS, RolloutConfig
from datagen.errors import ConfigError

DEFAULTS = {f.name: f.default for f in dataclasses.fields(RolloutConfig)}


def nonneg_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if not 0 <= v < 2**63:
        raise argparse.ArgumentTypeError(f"must be within 0 and 2**63, got {v}")
    return v


def pos_int(text: str) -> int:
    v = nonneg_int(text)
    if v == 0:
        raise argparse.ArgumentTypeError("must be >= 1")
    return v


def pos_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not v > 0 or v == float("inf"):
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return v


def unit_float(text: str) -> float:
    v = pos_float(text) if text.strip() not in ("0", "0.0") else 0.0
    if v > 1.0:
        raise argparse.ArgumentTypeError(f"must be within 0-1, got {text}")
    return v


# flag -> (config field, argparse keywords); every default is RolloutConfig's
_DATA_FLAGS = {
    "--width": ("width", {"type": pos_int, "help": "frame width in pixels"}),
    "--height": ("height", {"type": pos_int, "help": "frame height in pixels"}),
    "--seed": ("seed", {"type": nonneg_int, "help": "run seed"}),
    "--split": ("split", {"help": "train | val | test: disjoint scene ranges"}),
    "--hfov": ("hfov_deg", {"type": pos_float, "help": "horizontal field of view (degrees)"}),
    "--camera-height": ("camera_height_m", {"type": pos_float, "nargs": "+", "metavar": ("LO", "HI"),
                                            "help": "camera height (m), drawn per episode from LO-HI (one value: fixed)"}),
    "--radius": ("radius_m", {"type": pos_float, "nargs": "+", "metavar": ("LO", "HI"),
                              "help": "robot radius (m), drawn per episode from LO-HI (one value: fixed)"}),
    "--episodes-per-scene": ("episodes_per_scene", {"type": pos_int, "help": "consecutive episodes sharing a scene"}),
    "--max-steps": ("max_steps", {"type": pos_int, "help": "step limit of an episode"}),
    "--jpeg-quality": ("jpeg_quality", {"type": pos_int, "help": "JPEG quality of stored frames (1-100)"}),
    "--mcap": ("mcap", {"action": "store_const", "const": True,
                        "help": "also write episodes.mcap per shard (opens in Foxglove; stores every JPEG again)"}),
}
assert sorted(f for f, _ in _DATA_FLAGS.values()) == sorted(DATA_FLAGS)


def add_data_flags(p, defaults: dict | None = None) -> None:
    """The flags that shape the data; left unset they take the config's (or a recipe's) value."""
    g = p.add_argument_group("data (recorded in the manifest and the config hash)")
    for flag, (name, kw) in _DATA_FLAGS.items():
        shown = (defaults or {}).get(name, DEFAULTS[name])
        g.add_argument(flag, dest=name, default=None, **{**kw, "help": f"{kw['help']} (default {_show(shown)})"})


def data_settings(args) -> dict:
    """The data flags a user gave, as config fields."""
    out = {}
    for flag, (name, _) in _DATA_FLAGS.items():
        v = getattr(args, name, None)
        if v is None:
            continue
        if isinstance(v, list):
            if len(v) > 2:
                raise ConfigError(f"{flag} takes one value or a LO HI pair, got {len(v)} values")
            v = (v[0], v[-1])
        out[name] = v
    return out


def _show(v) -> str:
    if isinstance(v, tuple):
        return " ".join(f"{x:g}" for x in v)
    return "off" if v is False else str(v)


def dataset_arg(p) -> None:
    p.add_argument("dir", nargs="?", type=Path, default=Path("data"), help="dataset root (default ./data)")


def writable_dir(path: Path) -> None:
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"cannot create output directory {path}: {e.strerror}; choose another --out") from None
    if not os.access(path, os.W_OK):
        raise ConfigError(f"output directory {path} is not writable; choose another --out")


def command_line() -> str:
    return "datagen " + " ".join(sys.argv[1:])

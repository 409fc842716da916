"""Policies that drive the robot: a learner in the DAgger loop, or the subject of `datagen eval`.

A policy is told each episode (`reset`), then asked each step for up to 4 actions from
the egocentric frame and the instruction (`act`); datagen executes the first. `--policy`
names one of:

  http://host:port/path    a remote policy server (protocol: docs/policy-server.md)
  package.module:factory   an in-process Python policy: factory() returns the object
  path/to/ckpt.npz         a checkpoint of datagen's numpy baseline (`datagen train-baseline`)
  expert                   the task's own expert, acting from the true pose (checks the harness)
"""

from __future__ import annotations

import hashlib
import importlib
from pathlib import Path

from datagen.errors import ConfigError
from datagen.policies.base import EpisodeInfo, Policy, PolicyError, check_actions
from datagen.policies.baseline import BaselinePolicy
from datagen.policies.expert import ExpertPolicy
from datagen.policies.remote import RemotePolicy

__all__ = ["EpisodeInfo", "Policy", "PolicyError", "check_actions", "digest", "load"]


def load(spec: str, timeout_s: float = 10.0) -> Policy:
    """The policy a `--policy` value names; a clear ConfigError if it names nothing usable."""
    if spec == "expert":
        return ExpertPolicy()
    if spec.startswith(("http://", "https://")):
        return RemotePolicy(spec, timeout_s=timeout_s)
    path = Path(spec)
    if path.suffix == ".npz" or path.exists():
        return BaselinePolicy.load(path)
    if ":" in spec:
        module, _, attr = spec.partition(":")
        try:
            factory = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as e:
            raise ConfigError(f"--policy {spec}: cannot import {attr!r} from {module!r} ({e})") from None
        policy = factory()
        if not callable(getattr(policy, "act", None)):
            raise ConfigError(f"--policy {spec}: {attr}() returned {type(policy).__name__}, which has no act()")
        return policy
    raise ConfigError(f"--policy {spec!r} is none of: http://host:port/..., package.module:factory, "
                      "a baseline checkpoint (.npz, see `datagen train-baseline`), expert")


def digest(spec: str) -> str:
    """What identifies a policy's behaviour in a config hash: a checkpoint's content, else its name."""
    path = Path(spec)
    if path.is_file():
        return hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    return hashlib.sha256(spec.encode()).hexdigest()[:16]

"""The resolved configuration of a run: a frozen dataclass whose canonical hash names its shards.

Only what changes the data goes into the hash: task, split, seed, embodiment ranges,
resolution, episode layout. How work is spread (`shards`, `workers`, `out`, `resume`) is
not part of it, so `--workers 2` and `--workers 1` write the same shards.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass

from datagen.errors import ConfigError
from datagen.world import scenegen
from datagen.world.sim import check_resolution


_DAGGER_FIELDS = ("policy", "policy_digest", "dagger_round", "beta_p", "policy_timeout_s")


@dataclass(frozen=True)
class RolloutConfig:
    task: str = "vln"
    split: str = "train"
    seed: int = 0
    source: str = "gt"
    episodes_per_shard: int = 8
    episodes_per_scene: int = 8
    width: int = 224
    height: int = 224
    hfov_deg: float = 90.0
    camera_height_m: tuple[float, float] = (0.88, 1.25)
    radius_m: tuple[float, float] = (0.1, 0.3)
    max_steps: int = 500
    jpeg_quality: int = 90
    mcap: bool = False
    expert: str = "default"  # a task's alternative expert, e.g. objectnav "shortest"
    lowlevel_share: float = 70 / 640  # VLN: low-level samples per nav sample (the paper's 70k per 640k)
    # DAgger (`datagen dagger`): the learner that drives, its round and the beta schedule
    policy: str = ""  # a --policy value; "" = the expert drives (ground truth)
    policy_digest: str = ""  # the checkpoint's content hash, so a retrained learner is a new config
    dagger_round: int = 0
    beta_p: float = 0.75  # the expert acts with probability beta = beta_p ** round
    policy_timeout_s: float = 10.0

    def __post_init__(self):
        from datagen.tasks import get_task

        get_task(self.task)
        if self.split not in scenegen.SPLITS:
            raise ConfigError(f"unknown split {self.split!r}; use one of {', '.join(scenegen.SPLITS)}")
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or not 0 <= self.seed < 2**63:
            raise ConfigError(f"seed must be a whole number >= 0, got {self.seed!r}")
        for name, top in (("episodes_per_shard", 100_000), ("episodes_per_scene", 100_000), ("max_steps", 100_000)):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or not 1 <= v <= top:
                raise ConfigError(f"{name.replace('_', '-')} must be a whole number 1-{top:,d}, got {v!r}")
        check_resolution(self.width, self.height)
        if not 10.0 <= self.hfov_deg <= 150.0:
            raise ConfigError(f"hfov must be 10-150 degrees, got {self.hfov_deg}")
        for name, lo, hi in (("camera_height_m", 0.2, 2.0), ("radius_m", 0.05, 0.6)):
            a, b = getattr(self, name)
            if not (math.isfinite(a) and math.isfinite(b) and lo <= a <= b <= hi):
                raise ConfigError(f"{name} range ({a}, {b}) must satisfy {lo} <= low <= high <= {hi}")
        experts = getattr(get_task(self.task), "EXPERTS", ())
        if self.expert != "default" and self.expert not in experts:
            raise ConfigError(f"task {self.task} has no expert {self.expert!r}; "
                              f"choose one of: default{''.join(', ' + e for e in experts)}")
        if self.policy:
            if self.task not in ("vln", "objectnav"):
                raise ConfigError(f"DAgger relabels VLN and ObjectNav; --task {self.task} has no relabeler yet")
            if not isinstance(self.dagger_round, int) or self.dagger_round < 1:
                raise ConfigError(f"DAgger rounds count from 1, got {self.dagger_round!r}")
            if not 0.0 <= self.beta_p <= 1.0:
                raise ConfigError(f"--beta-p must be within 0-1, got {self.beta_p}")
            if not 0.0 < self.policy_timeout_s <= 600.0:
                raise ConfigError(f"--policy-timeout must be 0-600 s, got {self.policy_timeout_s}")
        if not (isinstance(self.lowlevel_share, (int, float)) and 0.0 <= self.lowlevel_share <= 1.0):
            raise ConfigError(f"--lowlevel-share must be within 0-1, got {self.lowlevel_share!r}")
        if not 1 <= self.jpeg_quality <= 100:
            raise ConfigError(f"jpeg quality must be 1-100, got {self.jpeg_quality}")

    @property
    def beta(self) -> float:
        """DAgger's mixing: the chance the expert takes a step of round `dagger_round`."""
        return self.beta_p ** self.dagger_round if self.policy else 1.0

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @property
    def config_hash(self) -> str:
        d = self.to_dict()
        if not self.policy:  # ground truth: DAgger's settings do not touch the data (hashes stay as they were)
            for k in _DAGGER_FIELDS:
                d.pop(k)
        canon = json.dumps(d, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(canon.encode()).hexdigest()

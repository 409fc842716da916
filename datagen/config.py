"""The resolved configuration of one slice: a frozen dataclass whose canonical hash names its
shards. Every default of the data is written here once (or in the world's embodiment), and
every variant of a config is derived from one with `dataclasses.replace`, so nothing a
layer relays can be lost on the way.

Only what changes the data goes into the hash: task, split, seed, embodiment ranges,
resolution, episode layout. How work is spread (shards, workers, executor, output) is not
part of it, so `--workers 2` and `--workers 1` write the same shards.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass

from datagen.errors import ConfigError
from datagen.language.lowlevel import PAPER_SHARE
from datagen.tasks import get_task
from datagen.world import scenegen
from datagen.world.embodiment import CAMERA_HEIGHT_M, HFOV_DEG, IMAGE_SIZE, RADIUS_M, check_resolution

MAX_STEPS = 500  # the paper's and VLN-CE's episode limit
_DAGGER_FIELDS = ("policy", "policy_digest", "dagger_round", "beta_p", "policy_timeout_s")
# fields added later: left out of the hash at their default, so older datasets keep their names
_LATER_FIELDS = {"scene_part": (0, 1), "task_params": ()}
# what a user may set beside a recipe: the fields that shape the data (the rest a recipe decides)
DATA_FLAGS = ("width", "height", "seed", "split", "hfov_deg", "camera_height_m", "radius_m", "episodes_per_scene",
              "max_steps", "jpeg_quality", "mcap")


@dataclass(frozen=True)
class RolloutConfig:
    task: str = "vln"
    split: str = "train"
    seed: int = 0
    source: str = "gt"
    episodes_per_shard: int = 8
    episodes_per_scene: int = 8
    width: int = IMAGE_SIZE[0]
    height: int = IMAGE_SIZE[1]
    hfov_deg: float = HFOV_DEG
    camera_height_m: tuple[float, float] = CAMERA_HEIGHT_M
    radius_m: tuple[float, float] = RADIUS_M
    max_steps: int = MAX_STEPS
    jpeg_quality: int = 90
    mcap: bool = False
    expert: str = "default"  # a task's alternative expert, e.g. objectnav "shortest"
    lowlevel_share: float = PAPER_SHARE  # low-level samples per nav sample, where the task makes them
    # DAgger: the learner that drives, its round and the beta schedule
    policy: str = ""  # a --policy value; "" = the expert drives (ground truth)
    policy_digest: str = ""  # the checkpoint's content hash, so a retrained learner is a new config
    dagger_round: int = 0
    beta_p: float = 0.75  # the expert acts with probability beta = beta_p ** round
    policy_timeout_s: float = 10.0
    # the slice's own world: scenes come from part k of n equal parts of the split's seed range
    # (a recipe gives each slice and DAgger round a part of its own); its episodes draw their own streams
    scene_part: tuple[int, int] = (0, 1)
    # (name, number) pairs a task reads from its recipe slice (EQA: the mean episode length its targets need)
    task_params: tuple = ()

    def __post_init__(self):
        task = get_task(self.task)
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
        if self.expert != "default" and self.expert not in task.experts:
            raise ConfigError(f"task {self.task} has no expert {self.expert!r}; "
                              f"choose one of: default{''.join(', ' + e for e in task.experts)}")
        if self.policy:
            if not task.has_relabeler:
                raise ConfigError(f"task {self.task} has no DAgger relabeler yet, so a learner cannot drive it")
            if not isinstance(self.dagger_round, int) or self.dagger_round < 1:
                raise ConfigError(f"DAgger rounds count from 1, got {self.dagger_round!r}")
            if not 0.0 <= self.beta_p <= 1.0:
                raise ConfigError(f"--beta-p must be within 0-1, got {self.beta_p}")
            if not 0.0 < self.policy_timeout_s <= 600.0:
                raise ConfigError(f"--policy-timeout must be 0-600 s, got {self.policy_timeout_s}")
        if not (isinstance(self.lowlevel_share, (int, float)) and 0.0 <= self.lowlevel_share <= 1.0):
            raise ConfigError(f"--lowlevel-share must be within 0-1, got {self.lowlevel_share!r}")
        if not all(isinstance(p, tuple) and len(p) == 2 and isinstance(p[0], str) and isinstance(p[1], (int, float))
                   for p in self.task_params):
            raise ConfigError(f"task_params must be (name, number) pairs, got {self.task_params!r}")
        k, n = self.scene_part
        if not (isinstance(k, int) and isinstance(n, int) and 0 <= k < n <= 4096):
            raise ConfigError(f"scene_part must be (k, n) with 0 <= k < n <= 4096, got {self.scene_part!r}")
        if not 1 <= self.jpeg_quality <= 100:
            raise ConfigError(f"jpeg quality must be 1-100, got {self.jpeg_quality}")

    def replace(self, **changes) -> "RolloutConfig":
        """This config with some fields changed, checked again."""
        return dataclasses.replace(self, **changes)

    def dagger_round_config(self, k: int, policy: str, policy_digest: str) -> "RolloutConfig":
        """Round k of DAgger over this slice: its own source, round and learner, and where the
        slice has a part of the world, the part after the previous round's."""
        part, n = self.scene_part
        if n > 1:
            part = part - max(self.dagger_round - 1, 0) + k - 1
        return self.replace(source=f"dagger-r{k}", dagger_round=k, policy=policy, policy_digest=policy_digest,
                            scene_part=(part, n))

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
        for k, default in _LATER_FIELDS.items():
            if getattr(self, k) == default:
                d.pop(k)
        canon = json.dumps(d, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(canon.encode()).hexdigest()

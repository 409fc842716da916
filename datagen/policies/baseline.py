"""datagen's baseline learner: small, numpy-only, trained in minutes on a CPU.

Not meant to be good: it makes the DAgger loop runnable end to end without a GPU.
Features: the frame shrunk to 8x8 RGB, the instruction's words hashed into 256 buckets,
the previous action one-hot, a bias. Model: ridge regression onto the one-hot next 4
actions (one closed-form solve, deterministic), argmax per position.
"""

from __future__ import annotations

import json
import zlib
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from datagen.errors import ConfigError, StoreError
from datagen.policies.base import EpisodeInfo, Policy
from datagen.store.reader import open_dataset

PIXELS = (8, 8)
WORD_BUCKETS = 256
RIDGE = 1.0
FORMAT = "datagen-baseline/1"


def features(frame: np.ndarray, instruction: str, prev_action: int) -> np.ndarray:
    img = cv2.resize(frame, PIXELS, interpolation=cv2.INTER_AREA).astype(np.float32).ravel() / 255.0 - 0.5
    words = np.zeros(WORD_BUCKETS, np.float32)
    for w in instruction.lower().replace(",", " ").replace(".", " ").split():
        words[zlib.crc32(w.encode()) % WORD_BUCKETS] += 1.0
    words /= max(float(np.linalg.norm(words)), 1.0)
    prev = np.zeros(4, np.float32)
    prev[prev_action] = 1.0
    return np.concatenate([img, words, prev, [1.0]]).astype(np.float32)


class BaselinePolicy(Policy):
    def __init__(self, weights: np.ndarray, meta: dict):
        self.weights, self.meta = weights, meta
        self.prev = 0

    def reset(self, episode: EpisodeInfo) -> None:
        self.prev = 0

    def act(self, frame: np.ndarray, instruction: str) -> list[int]:
        scores = features(frame, instruction, self.prev) @ self.weights
        out = [int(k) for k in scores.reshape(4, 4).argmax(axis=1)]
        self.prev = out[0]
        return out

    def save(self, path: Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez(tmp, weights=self.weights, meta=np.array(json.dumps(self.meta, sort_keys=True)))
        tmp.replace(path)
        return path

    @classmethod
    def load(cls, path: Path) -> "BaselinePolicy":
        try:
            with np.load(path, allow_pickle=False) as z:
                weights, meta = z["weights"], json.loads(str(z["meta"]))
        except FileNotFoundError:
            raise ConfigError(f"--policy {path}: no such checkpoint; make one with `datagen train-baseline`") from None
        except (OSError, ValueError, KeyError) as e:
            raise ConfigError(f"--policy {path}: not a datagen baseline checkpoint ({e})") from None
        if meta.get("format") != FORMAT or weights.shape[1] != 16:
            raise ConfigError(f"--policy {path}: not a {FORMAT} checkpoint")
        return cls(weights, meta)


def train(roots: list[Path], task: str | None = "vln", progress: bool = False) -> BaselinePolicy:
    """Fit on every nav sample of the datasets under `roots`."""
    xs, ys, episodes = [], [], 0
    datasets = [open_dataset(r) for r in roots]
    total = sum(d.num_episodes for d in datasets)
    with tqdm(total=total, unit="ep", desc="features", disable=not progress) as bar:
        for ds in datasets:
            for ep in ds.episodes(task=task, kinds=("nav",)):
                prev = 0
                for s in sorted(ep.samples, key=lambda s: s.step):
                    xs.append(features(ep.frames[s.step], s.instruction, prev))
                    y = np.zeros(16, np.float32)
                    y[np.arange(4) * 4 + np.asarray(s.actions)] = 1.0
                    ys.append(y)
                    prev = int(s.actions[0])
                episodes += 1
                bar.update(1)
    if not xs:
        raise StoreError(f"no {task or ''} nav samples under {', '.join(map(str, roots))} to train on; "
                         "make some with `datagen rollout`")
    x, y = np.stack(xs).astype(np.float64), np.stack(ys).astype(np.float64)
    weights = np.linalg.solve(x.T @ x + RIDGE * np.eye(x.shape[1]), x.T @ y).astype(np.float32)
    train_acc = float((((x @ weights).reshape(-1, 4, 4).argmax(2)) == y.reshape(-1, 4, 4).argmax(2))[:, 0].mean())
    meta = {"format": FORMAT, "samples": len(xs), "episodes": episodes, "task": task,
            "first_action_train_accuracy": round(train_acc, 4), "roots": [str(r) for r in roots]}
    return BaselinePolicy(weights, meta)

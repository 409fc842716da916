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

from datagen.errors import ConfigError, StoreError
from datagen.policies.base import EpisodeInfo, Policy
from datagen.progress import bar as progress_bar
from datagen.store.reader import open_dataset

PIXELS = (8, 8)
WORD_BUCKETS = 256
RIDGE = 1.0
ACCURACY_SAMPLES = 20_000  # train accuracy is measured on the first this many samples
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


def fit(episodes, total: int | None = None, progress: bool = False, meta: dict | None = None) -> BaselinePolicy:
    """Fit on the nav samples of `episodes` (reader Episodes), one episode in memory at a time:
    the normal equations are summed as it goes (X'X and X'Y: 453 x 453 and 453 x 16), so
    memory does not grow with the data. Train accuracy is measured on the first samples."""
    dim = PIXELS[0] * PIXELS[1] * 3 + WORD_BUCKETS + 4 + 1
    xtx, xty = np.zeros((dim, dim)), np.zeros((dim, 16))
    kept_x, kept_y, samples, n_episodes = [], [], 0, 0
    with progress_bar(total, "features", enabled=progress) as bar:
        for ep in episodes:
            prev, xs, ys = 0, [], []
            for s in sorted(ep.samples, key=lambda s: s.step):
                xs.append(features(ep.frames[s.step], s.instruction, prev))
                y = np.zeros(16, np.float32)
                y[np.arange(4) * 4 + np.asarray(s.actions)] = 1.0
                ys.append(y)
                prev = int(s.actions[0])
            if xs:
                x, y = np.stack(xs).astype(np.float64), np.stack(ys).astype(np.float64)
                xtx += x.T @ x
                xty += x.T @ y
                if samples < ACCURACY_SAMPLES:
                    kept_x.append(x[:ACCURACY_SAMPLES - samples].astype(np.float32))
                    kept_y.append(y[:ACCURACY_SAMPLES - samples].astype(np.float32))
                samples += len(xs)
            n_episodes += 1
            bar.update(1)
    if not samples:
        raise StoreError("no nav samples to train the baseline on; make some with `datagen rollout`")
    weights = np.linalg.solve(xtx + RIDGE * np.eye(dim), xty).astype(np.float32)
    x, y = np.concatenate(kept_x), np.concatenate(kept_y)
    train_acc = float((((x @ weights).reshape(-1, 4, 4).argmax(2)) == y.reshape(-1, 4, 4).argmax(2))[:, 0].mean())
    return BaselinePolicy(weights, {"format": FORMAT, "samples": samples, "episodes": n_episodes,
                                    "first_action_train_accuracy": round(train_acc, 4), **(meta or {})})


def train(roots: list[Path], task: str | None = "vln", progress: bool = False) -> BaselinePolicy:
    """Fit on every nav sample of `task` in the datasets under `roots`."""
    datasets = [open_dataset(r) for r in roots]
    episodes = (ep for ds in datasets for ep in ds.episodes(task=task, kinds=("nav",)))
    try:
        return fit(episodes, sum(d.num_episodes for d in datasets), progress,
                   {"task": task, "roots": [str(r) for r in roots]})
    except StoreError:
        raise StoreError(f"no {task or ''} nav samples under {', '.join(map(str, roots))} to train on; "
                         "make some with `datagen rollout`") from None

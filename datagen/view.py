"""`datagen view`: one episode as an H.264 video for people, with its instruction and the
action taken drawn on every frame."""

from __future__ import annotations

import textwrap
from pathlib import Path

import av
import cv2
import numpy as np

from datagen.store.reader import open_dataset
from datagen.store.labels import TOKENS

MIN_SIDE = 384


def _caption(frame: np.ndarray, lines: list[str], top: str) -> np.ndarray:
    h, w = frame.shape[:2]
    scale = max(1, int(np.ceil(MIN_SIDE / min(h, w))))
    big = cv2.resize(frame, (w * scale, h * scale), interpolation=cv2.INTER_NEAREST)
    line_h = 18
    panel = np.full((line_h * len(lines) + 10, big.shape[1], 3), 255, np.uint8)
    for k, line in enumerate(lines):
        cv2.putText(panel, line, (6, 16 + k * line_h), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.rectangle(big, (0, 0), (big.shape[1], 26), (0, 0, 0), -1)
    cv2.putText(big, top, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
    out = np.concatenate([big, panel], axis=0)
    return out[: out.shape[0] // 2 * 2, : out.shape[1] // 2 * 2]  # yuv420p wants even sides


def write_episode_video(root: Path, episode_id: str, out: Path, fps: int = 4) -> Path:
    """Write `episode_id` of the dataset at `root` to `out` (mp4, H.264)."""
    episode = open_dataset(root).episode(episode_id)
    info = episode.info
    nav = {s.step: s for s in episode.samples if s.kind == "nav"}
    width = episode.frames.shape[2] * max(1, int(np.ceil(MIN_SIDE / min(episode.frames.shape[1:3]))))
    wrap = max(20, width // 8)
    lines = textwrap.wrap(info["instruction"], wrap)
    out.parent.mkdir(parents=True, exist_ok=True)
    with av.open(str(out), "w") as container:
        stream = None
        for t, frame in enumerate(episode.frames):
            label = nav[t].actions if t in nav else None
            top = f"{info['task']} step {t}/{len(episode.frames) - 1}"
            if label:
                top += f"  next: {' '.join(TOKENS[a] for a in label)}"
            img = _caption(frame, lines, top)
            if stream is None:
                stream = container.add_stream("libx264", rate=fps)
                stream.width, stream.height, stream.pix_fmt = img.shape[1], img.shape[0], "yuv420p"
            for packet in stream.encode(av.VideoFrame.from_ndarray(img, format="rgb24")):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)
    return out

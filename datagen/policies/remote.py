"""A remote policy server over JSON/HTTP (the protocol: docs/policy-server.md).

One POST /act a step carrying the episode id (the server keeps the history), the step,
the instruction and the frame as base64 JPEG; 1-4 action tokens back. Timeouts and
connection errors are retried with exponential backoff, 429/503 after their Retry-After;
whatever still fails, or any answer that is not the protocol, is a PolicyError naming
what came back: the driver drops that episode and counts it.
"""

from __future__ import annotations

import base64
import json

import numpy as np

from datagen import net
from datagen.policies.base import EpisodeInfo, Policy, PolicyError, check_actions
from datagen.store.jpeg import encode_jpeg
from datagen.store.labels import TOKENS

PROTOCOL = "datagen-policy/1"
RETRIES = 3
BACKOFF_S = 0.5
MAX_WAIT_S = 30.0


class RemotePolicy(Policy):
    def __init__(self, url: str, timeout_s: float = 10.0, jpeg_quality: int = 90):
        self.url = url.rstrip("/")
        self.timeout_s, self.jpeg_quality = timeout_s, jpeg_quality
        self.episode_id, self.step = "", 0

    def reset(self, episode: EpisodeInfo) -> None:
        self.episode_id, self.step = episode.episode_id, 0
        self._post("/reset", {"protocol": PROTOCOL, "episode_id": episode.episode_id, "task": episode.task,
                              "instruction": episode.instruction})

    def act(self, frame: np.ndarray | None, instruction: str) -> list[int]:
        body = {"protocol": PROTOCOL, "episode_id": self.episode_id, "step": self.step, "instruction": instruction,
                "image_jpeg_b64": base64.b64encode(encode_jpeg(frame, self.jpeg_quality)).decode("ascii"),
                "width": int(frame.shape[1]), "height": int(frame.shape[0])}
        answer = self._post("/act", body)
        self.step += 1
        tokens = answer.get("actions") if isinstance(answer, dict) else None
        if not isinstance(tokens, list) or not all(isinstance(t, str) and t in TOKENS for t in tokens):
            raise PolicyError(f"policy server {self.url}/act answered {str(answer)[:120]!r}; expected "
                              f'{{"actions": [1-4 of {", ".join(TOKENS)}]}}')
        return check_actions([TOKENS.index(t) for t in tokens], f"policy server {self.url}/act")

    def _post(self, path: str, body: dict):
        try:
            raw = net.post(self.url + path, json.dumps(body).encode(), {"Content-Type": "application/json"},
                           self.timeout_s, RETRIES, BACKOFF_S, MAX_WAIT_S)
        except net.NetError as e:
            raise PolicyError(f"policy server {self.url}{path}: {e}; "
                              "check that the server is up and speaks docs/policy-server.md") from None
        try:
            return json.loads(raw)
        except ValueError:
            raise PolicyError(f"policy server {self.url}{path} answered non-JSON: {raw[:80]!r}") from None

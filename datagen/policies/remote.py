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
import socket
import time
import urllib.error
import urllib.request

import numpy as np

from datagen.policies import EpisodeInfo, Policy, PolicyError, check_actions
from datagen.world.actions import TOKENS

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
        from datagen.rollout import encode_jpeg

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
        data = json.dumps(body).encode()
        last = ""
        for attempt in range(RETRIES + 1):
            req = urllib.request.Request(self.url + path, data=data, method="POST",
                                         headers={"Content-Type": "application/json"})
            wait = BACKOFF_S * 2 ** attempt
            try:
                with urllib.request.urlopen(req, timeout=self.timeout_s) as resp:
                    raw = resp.read()
                try:
                    return json.loads(raw)
                except ValueError:
                    raise PolicyError(f"policy server {self.url}{path} answered non-JSON: {raw[:80]!r}") from None
            except urllib.error.HTTPError as e:
                last = f"HTTP {e.code} {e.reason}"
                if e.code not in (429, 500, 502, 503, 504):
                    break
                retry_after = e.headers.get("Retry-After") if e.headers else None
                if retry_after and retry_after.strip().isdigit():
                    wait = min(float(retry_after), MAX_WAIT_S)
            except (urllib.error.URLError, socket.timeout, TimeoutError, ConnectionError) as e:
                reason = getattr(e, "reason", e)
                last = f"timed out after {self.timeout_s:g} s" if isinstance(reason, (socket.timeout, TimeoutError)) \
                    else f"unreachable ({reason})"
            if attempt < RETRIES:
                time.sleep(wait)
        raise PolicyError(f"policy server {self.url}{path}: {last} (after {RETRIES + 1} attempts); "
                          "check that the server is up and speaks docs/policy-server.md")

"""Rephrasing with an LLM behind an OpenAI-compatible chat-completions endpoint.

Where: `DATAGEN_LLM_BASE_URL`, `DATAGEN_LLM_MODEL`, `DATAGEN_LLM_API_KEY` in the
environment, or a JSON file (`--llm-config`) with `base_url`, `model` and `api_key` (or
`api_key_env`, the name of a variable holding it). There is no default host. The system
prompt is the paper's, plus an instruction to keep every object, colour, number and
direction. Answers are cached on disk under (model, prompt version, input, seed), so a
second run makes no request; requests run a few at a time, with a timeout, and are retried
with backoff, after Retry-After on 429/503. A candidate that still fails is an error the
caller counts (and falls back to the lexicon for).
"""

from __future__ import annotations

import hashlib
import json
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from datagen import net
from datagen.errors import ConfigError

PAPER_PROMPT = ("Given a robot navigation task instruction, rephrase the instruction to make its grammar and "
                "structure more diverse while preserving its original meaning. Additionally, ensure all grammatical "
                "errors in the instruction are corrected. Use varied sentence structures and descriptions for objects "
                "and directions to enhance linguistic diversity. Keep the instructions clear and concise to ensure "
                "they remain suitable for a robot navigation system.")
KEEP = (" Keep every object, colour, number and direction of the original, in the same order. Reply with the "
        "rephrased instruction only.")
PROMPT_VERSION = "uninavid-1+keep-1"
RETRIES, BACKOFF_S, MAX_WAIT_S = 3, 1.0, 60.0


class LlmError(Exception):
    """One candidate could not be had (counted by the caller, never fatal)."""


@dataclass(frozen=True)
class LlmConfig:
    base_url: str
    model: str
    api_key: str = ""
    timeout_s: float = 30.0
    concurrency: int = 4

    @classmethod
    def load(cls, path: Path | None = None) -> "LlmConfig":
        data = {}
        if path is not None:
            try:
                data = json.loads(Path(path).read_text())
            except OSError as e:
                raise ConfigError(f"--llm-config {path}: {e.strerror}") from None
            except ValueError as e:
                raise ConfigError(f"--llm-config {path}: not valid JSON ({e})") from None
            if not isinstance(data, dict):
                raise ConfigError(f"--llm-config {path}: expected a JSON object with base_url and model")
            unknown = set(data) - {"base_url", "model", "api_key", "api_key_env", "timeout_s", "concurrency"}
            if unknown:
                raise ConfigError(f"--llm-config {path}: unknown keys {sorted(unknown)}")
        base = data.get("base_url") or os.environ.get("DATAGEN_LLM_BASE_URL", "")
        model = data.get("model") or os.environ.get("DATAGEN_LLM_MODEL", "")
        if data.get("api_key_env"):
            key = os.environ.get(data["api_key_env"], "")
        else:
            key = data.get("api_key") or os.environ.get("DATAGEN_LLM_API_KEY", "")
        if not base or not model:
            raise ConfigError("--backend llm needs an endpoint: set DATAGEN_LLM_BASE_URL and DATAGEN_LLM_MODEL "
                              "(and DATAGEN_LLM_API_KEY), or pass --llm-config FILE with base_url and model")
        if not base.startswith(("http://", "https://")):
            raise ConfigError(f"LLM base_url {base!r} must start with http:// or https://")
        try:
            timeout, conc = float(data.get("timeout_s", 30.0)), int(data.get("concurrency", 4))
        except (TypeError, ValueError):
            raise ConfigError("--llm-config: timeout_s and concurrency must be numbers") from None
        if not (0 < timeout <= 600 and 1 <= conc <= 64):
            raise ConfigError("--llm-config: timeout_s must be 0-600 and concurrency 1-64")
        return cls(base.rstrip("/"), model, key, timeout, conc)


class LlmRephraser:
    def __init__(self, config: LlmConfig, cache_dir: Path):
        self.config, self.cache_dir = config, Path(cache_dir)
        self.requests = 0

    def _key(self, text: str, seed: int) -> str:
        return hashlib.sha256(json.dumps([self.config.model, PROMPT_VERSION, text, seed]).encode()).hexdigest()

    def many(self, jobs: list[tuple[str, int]]) -> list[str | LlmError]:
        """Candidates for (text, seed) jobs, in order, a few requests at a time."""
        with ThreadPoolExecutor(self.config.concurrency) as pool:
            return list(pool.map(lambda job: self._one(*job), jobs))

    def _one(self, text: str, seed: int) -> str | LlmError:
        path = self.cache_dir / (key := self._key(text, seed))[:2] / f"{key}.json"
        try:
            return json.loads(path.read_text())["text"]
        except (OSError, ValueError, KeyError, TypeError):
            pass
        try:
            out = self._request(text, seed)
        except LlmError as e:
            return e
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.{id(text)}.tmp")
        tmp.write_text(json.dumps({"text": out, "model": self.config.model, "prompt": PROMPT_VERSION}))
        os.replace(tmp, path)
        return out

    def _request(self, text: str, seed: int) -> str:
        body = json.dumps({"model": self.config.model, "temperature": 0.9, "seed": seed,
                           "messages": [{"role": "system", "content": PAPER_PROMPT + KEEP},
                                        {"role": "user", "content": text}]}).encode()
        headers = {"Content-Type": "application/json"}
        if self.config.api_key:
            headers["Authorization"] = f"Bearer {self.config.api_key}"
        try:
            raw = net.post(self.config.base_url + "/chat/completions", body, headers, self.config.timeout_s,
                           RETRIES, BACKOFF_S, MAX_WAIT_S, on_attempt=self._count)
        except net.NetError as e:
            raise LlmError(str(e)) from None
        try:
            content = json.loads(raw)["choices"][0]["message"]["content"]
        except (ValueError, KeyError, IndexError, TypeError):
            raise LlmError(f"malformed answer {raw[:60]!r}") from None
        if not isinstance(content, str) or not content.strip():
            raise LlmError("empty answer")
        return content.strip().strip('"')

    def _count(self) -> None:
        self.requests += 1

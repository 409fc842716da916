"""One JSON POST with timeouts and retries, for the outside services datagen talks to (a
policy server, an LLM endpoint): connection errors, timeouts and 429/5xx are retried with
exponential backoff (after Retry-After where the server gives one); the rest fail at once."""

from __future__ import annotations

import socket
import time
import urllib.error
import urllib.request

RETRIED_STATUS = (429, 500, 502, 503, 504)


class NetError(Exception):
    """The request failed for good; the message says how (for the caller's own error)."""


def post(url: str, body: bytes, headers: dict, timeout_s: float, retries: int, backoff_s: float,
         max_wait_s: float, on_attempt=None) -> bytes:
    last = ""
    for attempt in range(retries + 1):
        wait = backoff_s * 2 ** attempt
        if on_attempt:
            on_attempt()
        req = urllib.request.Request(url, data=body, headers=headers, method="POST")
        try:
            with urllib.request.urlopen(req, timeout=timeout_s) as resp:
                return resp.read()
        except urllib.error.HTTPError as e:
            last = f"HTTP {e.code} {e.reason}"
            if e.code not in RETRIED_STATUS:
                break
            retry_after = e.headers.get("Retry-After") if e.headers else None
            if retry_after and retry_after.strip().replace(".", "", 1).isdigit():
                wait = min(float(retry_after), max_wait_s)
        except (urllib.error.URLError, socket.timeout, TimeoutError, ConnectionError) as e:
            reason = getattr(e, "reason", e)
            last = f"timed out after {timeout_s:g} s" if isinstance(reason, (socket.timeout, TimeoutError)) \
                else f"unreachable ({reason})"
        if attempt < retries:
            time.sleep(wait)
    raise NetError(f"{last} (after {attempt + 1} attempts)")

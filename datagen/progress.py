"""Progress for people: a tqdm bar on a terminal; in a log (stderr not a TTY: a cluster job, a
pipe) a plain line every PERIOD_S seconds and one at the end, never carriage returns."""

from __future__ import annotations

import sys
import time

from tqdm import tqdm

PERIOD_S = 30.0


def bar(total: int | None, desc: str, unit: str = "ep", enabled: bool = True, file=None):
    file = sys.stderr if file is None else file
    if enabled and not file.isatty():
        return LogLines(total, desc, unit, file)
    return tqdm(total=total, unit=unit, desc=desc, disable=not enabled, file=file, dynamic_ncols=True)


class LogLines:
    """The part of tqdm's interface the commands use, as periodic lines."""

    def __init__(self, total: int | None, desc: str, unit: str, file):
        self.total, self.desc, self.unit, self.file = total, desc, unit, file
        self.n, self.postfix = 0, ""
        self.t0 = self.last = time.monotonic()

    def update(self, n: int = 1) -> None:
        self.n += n
        now = time.monotonic()
        if now - self.last >= PERIOD_S:
            self.last = now
            self._line()

    def set_postfix_str(self, text: str, refresh: bool = False) -> None:
        self.postfix = text

    def close(self) -> None:
        if self.n:
            self._line()
        self.n = 0

    def _line(self) -> None:
        of = f"/{self.total}" if self.total else ""
        pct = f" ({self.n / self.total:.0%})" if self.total else ""
        tail = f", {self.postfix}" if self.postfix else ""
        print(f"{self.desc}: {self.n}{of} {self.unit}{pct} in {time.monotonic() - self.t0:.0f} s{tail}",
              file=self.file, flush=True)

    def __enter__(self) -> "LogLines":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

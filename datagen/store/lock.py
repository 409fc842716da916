"""One writer per dataset: an exclusive `flock` on OUT/.datagen.lock for the life of a run.
The kernel drops it when the holder dies, so a killed run never leaves a stale lock."""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

from datagen.errors import StoreError
from datagen.store import layout


class OutputLock:
    def __init__(self, root: Path):
        self.path = layout.lock_file(root)
        self.fd = None

    def __enter__(self) -> "OutputLock":
        self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(self.fd, 64, 0).decode(errors="replace").strip() or "?"
            os.close(self.fd)
            raise StoreError(f"another datagen run (pid {holder}) is writing to {self.path.parent}; "
                             "wait for it to finish or choose another --out") from None
        os.ftruncate(self.fd, 0)
        os.pwrite(self.fd, str(os.getpid()).encode(), 0)
        return self

    def __exit__(self, *exc) -> None:
        os.close(self.fd)

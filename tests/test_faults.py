"""Faults: killed runs and workers, Ctrl-C, a full disk, a second run on the same output,
and files that rot on disk. Each ends in whole shards only, a clear message, and a resume
that gives the dataset an uninterrupted run gives."""

from __future__ import annotations

import os
import random
import resource
import shlex
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from datagen import cli
from tests.conftest import SMALL
from tests.helpers import same_data

ARGS = ["--shards", "4", "--episodes-per-shard", "2", *SMALL]


def _start(out: Path, *extra: str, limit_bytes: int | None = None, workers: str = "2") -> subprocess.Popen:
    def limits():
        if limit_bytes is not None:  # writes past this fail with EFBIG, as on a full disk
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))

    cmd = [sys.executable, "-m", "datagen.cli", "rollout", "--out", str(out), *ARGS, "--workers", workers, *extra]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=limits, env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"})


def _finished(out: Path) -> int:
    return len(list((out / "shards").glob("*/manifest.json"))) if (out / "shards").is_dir() else 0


def _wait_for(pred, timeout=60.0):
    t0 = time.time()
    while not pred():
        if time.time() - t0 > timeout:
            raise AssertionError("timed out waiting")
        time.sleep(0.05)


def _resume(out: Path) -> None:
    assert cli.main(["rollout", "--out", str(out), *ARGS, "--workers", "2", "--resume"]) == 0
    assert not list((out / "shards").glob(".tmp-*"))
    assert cli.main(["validate", str(out)]) == 0


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("whole")
    assert cli.main(["rollout", "--out", str(out), *ARGS, "--workers", "2"]) == 0
    return out


@pytest.mark.parametrize("seed", [3, 11])
def test_sigkill_the_whole_run_then_resume(uninterrupted, tmp_path, seed):
    out = tmp_path / "k"
    after = random.Random(seed).choice([1, 2, 3])  # the seeded point: after this many finished shards
    p = _start(out)
    _wait_for(lambda: _finished(out) >= after or p.poll() is not None)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    _resume(out)
    assert same_data(out, uninterrupted)


def _workers(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text().rsplit(")", 1)[1].split()
                cmd = (d / "cmdline").read_bytes()
            except OSError:
                continue
            if int(stat[1]) == pid and b"spawn_main" in cmd:
                out.append(int(d.name))
    return out


def test_sigkill_one_worker_then_resume(uninterrupted, tmp_path):
    out = tmp_path / "w"
    p = _start(out)
    _wait_for(lambda: len(_workers(p.pid)) >= 2 and _finished(out) >= 1)
    os.kill(_workers(p.pid)[0], signal.SIGKILL)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 2 and "worker process died" in err and "--resume" in err
    assert "Traceback" not in err
    _resume(out)
    assert same_data(out, uninterrupted)


def test_ctrl_c_stops_cleanly_and_says_how_to_resume(uninterrupted, tmp_path):
    out = tmp_path / "my data"  # a space: the hint must paste back into a shell as it is
    p = _start(out)
    _wait_for(lambda: _finished(out) >= 1)
    t0 = time.time()
    os.killpg(p.pid, signal.SIGINT)  # what a terminal's Ctrl-C sends
    _, err = p.communicate(timeout=30)
    assert time.time() - t0 < 10
    assert p.returncode == 130 and "Resume with: datagen rollout" in err and "--resume" in err
    assert not list((out / "shards").glob(".tmp-*"))
    assert cli.main(["validate", str(out)]) == 0  # whole shards only
    hint = shlex.split(err.split("Resume with: ", 1)[1])
    assert hint[0] == "datagen" and hint[hint.index("--out") + 1] == str(out) and hint[-1] == "--resume"
    assert cli.main(hint[1:]) == 0  # the hint as a shell would run it
    assert same_data(out, uninterrupted)


def test_full_disk_is_a_clear_error_and_resume_completes(uninterrupted, tmp_path):
    out = tmp_path / "f"
    p = _start(out, limit_bytes=120_000, workers="1")
    _, err = p.communicate(timeout=120)
    assert p.returncode == 2 and "Traceback" not in err, err
    assert str(out) in err and "disk full" in err and "--resume" in err
    assert err.strip().count("\n") == 0
    assert not list((out / "shards").glob(".tmp-*"))
    if _finished(out):
        assert cli.main(["validate", str(out)]) == 0
    _resume(out)  # space freed (no limit now)
    assert same_data(out, uninterrupted)


def test_a_second_run_on_the_same_output_is_refused(tmp_path, capsys):
    out = tmp_path / "l"
    p = _start(out, "--shards", "40", workers="1")  # long enough to still hold the lock below
    lock = out / ".datagen.lock"
    _wait_for(lambda: lock.exists() and lock.read_text().strip() == str(p.pid))
    refused = 0
    try:
        for argv in (["rollout", "--out", str(out), *ARGS], ["augment", str(out)],
                     ["dagger", "--policy", "expert", "--out", str(out), "--eval-episodes", "0", "--quiet"]):
            assert cli.main(argv) == 2
            assert f"another datagen run (pid {p.pid})" in capsys.readouterr().err
            refused += 1
        assert p.poll() is None and refused == 3
    finally:
        os.killpg(p.pid, signal.SIGKILL)  # a crash: the kernel drops the flock
        p.wait()
    _resume(out)


# -- bit rot ------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def rich(uninterrupted, tmp_path_factory):
    """A dataset with every file kind: tables, MCAP, overlays."""
    out = tmp_path_factory.mktemp("rich") / "d"
    assert cli.main(["rollout", "--out", str(out), "--shards", "2", "--episodes-per-shard", "1", *SMALL, "--mcap",
                     "--workers", "1"]) == 0
    assert cli.main(["augment", str(out), "--variants", "1"]) == 0
    assert cli.main(["validate", str(out)]) == 0
    return out


def _corrupt(root: Path, rng: random.Random) -> str:
    shards = sorted(d for d in (root / "shards").iterdir() if not d.name.startswith("."))
    files = sorted(p for d in shards for p in d.rglob("*") if p.is_file())
    target = rng.choice(files)
    op = rng.choice(["flip", "truncate", "delete", "swap"])
    data = target.read_bytes()
    if op == "flip":
        k = rng.randrange(len(data))
        target.write_bytes(data[:k] + bytes([data[k] ^ (1 << rng.randrange(8))]) + data[k + 1:])
    elif op == "truncate":
        target.write_bytes(data[: rng.randrange(len(data))])
    elif op == "delete":
        target.unlink()
    else:  # swap with the same file of another shard
        home = root / "shards" / target.relative_to(root / "shards").parts[0]
        rel = target.relative_to(home)
        other = next((d / rel for d in shards if d != home and (d / rel).exists()), None)
        if other is None or other.read_bytes() == data:
            return ""
        target.write_bytes(other.read_bytes())
        other.write_bytes(data)
    return f"{op} {target.relative_to(root)}"


@pytest.mark.parametrize("seed", range(10))
def test_validate_finds_every_corruption_and_the_reader_names_files(rich, tmp_path, seed):
    from datagen.errors import StoreError
    from datagen.store import open_dataset
    from datagen.store.validate import validate

    root = shutil.copytree(rich, tmp_path / "d")
    what = _corrupt(root, random.Random(seed))
    if not what:
        pytest.skip("swapped two identical files")
    faults = validate(root).faults
    assert faults, f"validate missed: {what}"
    try:  # the reader: data, or datagen's own error naming the file; never a bare pyarrow traceback
        for ep in open_dataset(root).episodes(instructions="all"):
            pass
    except StoreError as e:
        assert "/" in str(e)

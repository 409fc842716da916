"""The command behaves like the ecosystem's tools: --version, one "datagen:" prefix on errors,
and a quiet exit when the reader of its output goes away."""

from __future__ import annotations

import subprocess
import sys

from datagen import __version__, cli


def test_version(capsys):
    assert cli.main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"datagen {__version__}"


def test_errors_carry_one_prefix(capsys):
    for argv in (["--bogus"], ["rollout", "--shards", "x"], ["rollout", "--task", "fly"]):
        assert cli.main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("datagen: error: ") and "datagen: error: datagen" not in err, err
        assert err.count("datagen:") == 1


def test_a_closed_pipe_is_a_quiet_exit(reference):
    """`datagen stats DIR | head -1`: the reader closes the pipe before datagen has written."""
    p = subprocess.Popen([sys.executable, "-m", "datagen.cli", "stats", str(reference)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE)
    p.stdout.close()
    _, err = p.communicate(timeout=60)
    assert p.returncode == 141 and b"Traceback" not in err and b"BrokenPipe" not in err, err


def test_progress_in_a_log_is_plain_lines(tmp_path):
    """stderr not a TTY (a cluster job's log): no carriage returns, a plain line at the end."""
    p = subprocess.run([sys.executable, "-m", "datagen.cli", "rollout", "--out", str(tmp_path / "d"), "--shards", "1",
                        "--episodes-per-shard", "2", "--width", "32", "--height", "32", "--workers", "1"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and "\r" not in p.stderr
    assert "episodes: 2/2 ep (100%)" in p.stderr and "frames/s" in p.stderr


def test_the_dataset_commands_show_progress_and_take_quiet(reference, tmp_path):
    for argv in (["validate", str(reference)], ["stats", str(reference)],
                 ["export", str(reference), "--format", "uninavid", "--out", str(tmp_path / "u"), "--dry-run"]):
        loud = subprocess.run([sys.executable, "-m", "datagen.cli", *argv], capture_output=True, text=True, timeout=120)
        quiet = subprocess.run([sys.executable, "-m", "datagen.cli", *argv, "--quiet"], capture_output=True, text=True,
                               timeout=120)
        assert loud.returncode == quiet.returncode == 0, loud.stderr
        assert "shards " in loud.stderr and "2/2 shard (100%)" in loud.stderr and "\r" not in loud.stderr
        assert quiet.stderr == ""

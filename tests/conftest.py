"""Shared fixtures: small real scenes, built once per session."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("LP_NUM_THREADS", "0")

import pytest  # noqa: E402

from datagen.world import scenegen  # noqa: E402
from datagen.world.navmap import NavMap  # noqa: E402


@pytest.fixture(scope="session")
def scene7():
    return scenegen.generate(7)


@pytest.fixture(scope="session")
def navmaps7(scene7):
    return {r: NavMap.build(scene7, r) for r in (0.1, 0.2, 0.3)}


SMALL = ["--task", "vln", "--width", "64", "--height", "48", "--quiet", "--episodes-per-scene", "4"]


def rollout(out, *extra: str) -> int:
    from datagen import cli

    return cli.main(["rollout", "--out", str(out), *SMALL, *extra])


@pytest.fixture(scope="session")
def reference(tmp_path_factory):
    """2 shards x 2 episodes, one worker: the dataset other tests compare with (never modify it)."""
    out = tmp_path_factory.mktemp("ref")
    assert rollout(out, "--shards", "2", "--episodes-per-shard", "2", "--workers", "1") == 0
    return out


@pytest.fixture
def dataset_copy(reference, tmp_path):
    """A copy of the reference dataset that a test may damage."""
    import shutil

    return shutil.copytree(reference, tmp_path / "copy")

"""Shared fixtures: small real scenes, built once per session."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("LP_NUM_THREADS", "1")

import pytest  # noqa: E402

from datagen.world import scenegen  # noqa: E402
from datagen.world.navmap import NavMap  # noqa: E402


@pytest.fixture(scope="session")
def scene7():
    return scenegen.generate(7)


@pytest.fixture(scope="session")
def navmaps7(scene7):
    return {r: NavMap.build(scene7, r) for r in (0.1, 0.2, 0.3)}

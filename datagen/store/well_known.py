"""Names shared by the MCAP writer, its readers and tests: topics, schema names, files."""

from __future__ import annotations

import json
from functools import lru_cache

from datagen.store.schema import SCHEMAS_DIR

TOPIC_RGB = "/camera/rgb"
TOPIC_TF = "/tf"
TOPIC_PLAN = "/plan"
TOPIC_SCENE = "/scene"
TOPIC_MOVING = "/scene/moving"  # what a task moves each step (following: the humans)
TOPIC_MAP = "/map"
TOPIC_STEP = "/datagen/step"

SCHEMA_OF_TOPIC = {
    TOPIC_RGB: "foxglove.CompressedImage",
    TOPIC_TF: "foxglove.FrameTransform",
    TOPIC_PLAN: "foxglove.PosesInFrame",
    TOPIC_SCENE: "foxglove.SceneUpdate",
    TOPIC_MOVING: "foxglove.SceneUpdate",
    TOPIC_MAP: "foxglove.Grid",
    TOPIC_STEP: "datagen.Step",
}

FRAME_WORLD, FRAME_AGENT, FRAME_CAMERA = "world", "agent", "camera"
SCHEMA_ENCODING = "jsonschema"
MESSAGE_ENCODING = "json"
EPISODE_METADATA = "datagen.episode"
STEP_NS = 250_000_000  # 4 steps a second of log time
EPISODE_GAP_NS = 1_000_000_000


@lru_cache(maxsize=None)
def schema_bytes(name: str) -> bytes:
    """The JSON schema of a message, read from schemas/foxglove or schemas/datagen."""
    package, _, msg = name.partition(".")
    return (SCHEMAS_DIR / package / f"{msg}.json").read_bytes()


def schema_json(name: str) -> dict:
    return json.loads(schema_bytes(name))

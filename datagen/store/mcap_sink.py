"""The MCAP sink: episodes as a robotics log that Foxglove opens with nothing else.

JSON-encoded Foxglove well-known messages (schemas in `schemas/foxglove/`): the camera on
`/camera/rgb` (the very JPEG bytes of frames.parquet, base64 as JSON requires), the agent
and camera on `/tf`, the expert path on `/plan`, walls and objects on `/scene`, the
occupancy grid on `/map`, and a `datagen.Step` message (action, label, instruction) on
`/datagen/step`. Episodes follow each other in log time, one metadata record each.
Chunked and zstd-compressed, with CRCs. Opt-in: it stores every JPEG a second time.
"""

from __future__ import annotations

import base64
import json
import math
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType, Writer

from datagen.store import well_known as wk

# the optical frame (z forward, x right, y down) inside the agent frame (x forward, z up)
_OPTICAL = (-0.5, 0.5, -0.5, 0.5)


def _time(ns: int) -> dict:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _yaw_quat(yaw: float) -> dict:
    return {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)}


def _pose(x, y, z, yaw=0.0) -> dict:
    return {"position": {"x": float(x), "y": float(y), "z": float(z)}, "orientation": _yaw_quat(float(yaw))}


def entity(rec: dict, stamp: dict) -> dict:
    """A plain entity record (see `world/markup.py`) as a foxglove.SceneEntity."""
    out = {"timestamp": stamp, "frame_id": wk.FRAME_WORLD, "id": rec["id"], "lifetime": {"sec": 0, "nsec": 0},
           "frame_locked": False, "metadata": [{"key": k, "value": str(v)} for k, v in rec.get("metadata", {}).items()]}
    for kind in ("cubes", "cylinders", "spheres"):
        prims = []
        for p in rec.get(kind, ()):
            r, g, b, a = p["rgba"]
            sx, sy, sz = p["size"]
            prim = {"pose": _pose(*p["pos"], p.get("yaw", 0.0)), "size": {"x": sx, "y": sy, "z": sz},
                    "color": {"r": r, "g": g, "b": b, "a": a}}
            if kind == "cylinders":
                prim |= {"bottom_scale": 1.0, "top_scale": 1.0}
            prims.append(prim)
        out[kind] = prims
    return out


def occupancy_grid(occ: np.ndarray, x0: float, y0: float, cell: float, stamp: dict) -> dict:
    """A foxglove.Grid of the occupancy (0 free, 100 occupied), rows along +y."""
    data = (occ.astype(np.uint8) * 100).tobytes()
    return {"timestamp": stamp, "frame_id": wk.FRAME_WORLD, "pose": _pose(x0, y0, 0.0), "column_count": int(occ.shape[1]),
            "cell_size": {"x": cell, "y": cell}, "row_stride": int(occ.shape[1]), "cell_stride": 1,
            "fields": [{"name": "occupancy", "offset": 0, "type": 1}], "data": base64.b64encode(data).decode()}


class McapSink:
    """`with McapSink(path) as sink: sink.add_episode(...)`; the file is finished on exit."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self._file = None
        self._writer: Writer | None = None
        self._channels: dict[str, int] = {}
        self.clock_ns = 0

    def __enter__(self) -> "McapSink":
        self._file = open(self.path, "wb")
        self._writer = Writer(self._file, compression=CompressionType.ZSTD, enable_crcs=True, enable_data_crcs=True)
        self._writer.start(profile="", library="datagen")
        for topic, schema in wk.SCHEMA_OF_TOPIC.items():
            sid = self._writer.register_schema(schema, wk.SCHEMA_ENCODING, wk.schema_bytes(schema))
            self._channels[topic] = self._writer.register_channel(topic, wk.MESSAGE_ENCODING, sid)
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            if exc_type is None:
                self._writer.finish()
        finally:
            self._file.close()

    def _put(self, topic: str, t_ns: int, msg: dict, seq: int = 0) -> None:
        self._writer.add_message(self._channels[topic], t_ns, json.dumps(msg, separators=(",", ":")).encode(), t_ns, seq)

    def add_episode(self, episode: dict, frames: dict, labels: list, scene: list[dict], occupancy,
                    moving=None) -> None:
        """One episode: its row, its frame columns (rgb, x, y, yaw, action), labels per step,
        the entity records of its scene, (occ, x0, y0, cell) of its map or None, and
        `moving(t)`: the entity records a task moves at step t (the humans), if any."""
        t0 = self.clock_ns + wk.EPISODE_GAP_NS
        stamp = _time(t0)
        h = float(episode["camera_height"])
        self._put(wk.TOPIC_SCENE, t0, {"deletions": [{"timestamp": stamp, "type": 1, "id": ""}],
                                       "entities": [entity(e, stamp) for e in scene]})
        if occupancy is not None:
            occ, x0, y0, cell = occupancy
            self._put(wk.TOPIC_MAP, t0, occupancy_grid(occ, x0, y0, cell, stamp))
        self._put(wk.TOPIC_PLAN, t0, {"timestamp": stamp, "frame_id": wk.FRAME_WORLD,
                                      "poses": [_pose(x, y, 0.0, yaw) for x, y, yaw in
                                                zip(frames["x"], frames["y"], frames["yaw"])]})
        n = len(frames["step"])
        for t in range(n):
            ts_ns = t0 + t * wk.STEP_NS
            st = _time(ts_ns)
            if moving is not None:
                self._put(wk.TOPIC_MOVING, ts_ns, {"deletions": [], "entities": [entity(e, st) for e in moving(t)]}, t)
            self._put(wk.TOPIC_TF, ts_ns, {"timestamp": st, "parent_frame_id": wk.FRAME_WORLD,
                                           "child_frame_id": wk.FRAME_AGENT,
                                           "translation": {"x": frames["x"][t], "y": frames["y"][t], "z": 0.0},
                                           "rotation": _yaw_quat(frames["yaw"][t])}, t)
            self._put(wk.TOPIC_TF, ts_ns, {"timestamp": st, "parent_frame_id": wk.FRAME_AGENT,
                                           "child_frame_id": wk.FRAME_CAMERA,
                                           "translation": {"x": 0.0, "y": 0.0, "z": h},
                                           "rotation": dict(zip("xyzw", _OPTICAL))}, t)
            self._put(wk.TOPIC_RGB, ts_ns, {"timestamp": st, "frame_id": wk.FRAME_CAMERA,
                                            "data": base64.b64encode(frames["rgb"][t]).decode(), "format": "jpeg"}, t)
            self._put(wk.TOPIC_STEP, ts_ns, {"episode_id": episode["episode_id"], "task": episode["task"], "step": t,
                                             "action": int(frames["action"][t]), "label": labels[t],
                                             "instruction": episode["instruction"]}, t)
        self._writer.add_metadata(wk.EPISODE_METADATA, {"id": episode["episode_id"], "task": episode["task"],
                                                        "instruction": episode["instruction"],
                                                        "success": str(bool(episode["success"])).lower(),
                                                        "start_ns": str(t0), "steps": str(n)})
        self.clock_ns = t0 + n * wk.STEP_NS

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
from datagen.world.palette import rgba

# the optical frame (z forward, x right, y down) inside the agent frame (x forward, z up)
_OPTICAL = (-0.5, 0.5, -0.5, 0.5)


def _time(ns: int) -> dict:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _yaw_quat(yaw: float) -> dict:
    return {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)}


def _pose(x, y, z, yaw=0.0) -> dict:
    return {"position": {"x": float(x), "y": float(y), "z": float(z)}, "orientation": _yaw_quat(float(yaw))}


def _color(name: str) -> dict:
    try:
        r, g, b, a = rgba(name)
    except KeyError:
        r, g, b, a = 0.6, 0.6, 0.6, 1.0
    return {"r": r, "g": g, "b": b, "a": a}


def scene_entities(spec, stamp: dict) -> list[dict]:
    """Walls and every object as SceneEntity cubes/cylinders/spheres, named by their ids."""
    entities = []

    def primitives(parts):
        out = {"cubes": [], "cylinders": [], "spheres": []}
        for p in parts:
            if p.material in ("floor", "ceiling"):
                continue
            pose = _pose(*p.pos, p.yaw)
            if p.shape == "box":
                out["cubes"].append({"pose": pose, "size": {"x": 2 * p.size[0], "y": 2 * p.size[1], "z": 2 * p.size[2]},
                                     "color": _color(p.color)})
            elif p.shape == "cylinder":
                d = 2 * p.size[0]
                out["cylinders"].append({"pose": pose, "size": {"x": d, "y": d, "z": 2 * p.size[1]}, "bottom_scale": 1.0,
                                         "top_scale": 1.0, "color": _color(p.color)})
            else:
                d = 2 * p.size[0]
                out["spheres"].append({"pose": pose, "size": {"x": d, "y": d, "z": d}, "color": _color(p.color)})
        return out

    entities.append({"timestamp": stamp, "frame_id": wk.FRAME_WORLD, "id": "walls", "lifetime": {"sec": 0, "nsec": 0},
                     "frame_locked": False, "metadata": [{"key": "kind", "value": "walls"}],
                     **primitives(spec.structure)})
    for obj in spec.objects:
        entities.append({"timestamp": stamp, "frame_id": wk.FRAME_WORLD, "id": obj.id, "lifetime": {"sec": 0, "nsec": 0},
                         "frame_locked": False,
                         "metadata": [{"key": "category", "value": obj.category}, {"key": "color", "value": obj.color},
                                      {"key": "room", "value": obj.room}],
                         **primitives(obj.parts)})
    return entities


def human_entities(tracks: dict, t: int, stamp: dict) -> list[dict]:
    """Each human of a following episode at step t: a body in its top's colour and a head."""
    from datagen.world.humans import AVATARS, HUMAN_RADIUS_M

    colors = {a.key: a.top_color for a in AVATARS}
    out = []
    for key, track in sorted(tracks.items()):
        x, y, yaw = track[min(t, len(track) - 1)]
        d = 2 * HUMAN_RADIUS_M
        out.append({"timestamp": stamp, "frame_id": wk.FRAME_WORLD, "id": f"human/{key}", "lifetime": {"sec": 0, "nsec": 0},
                    "frame_locked": False, "metadata": [{"key": "avatar", "value": key}],
                    "cylinders": [{"pose": _pose(x, y, 0.75, yaw), "size": {"x": d, "y": d, "z": 1.5}, "bottom_scale": 1.0,
                                   "top_scale": 1.0, "color": _color(colors.get(key, "gray"))}],
                    "spheres": [{"pose": _pose(x, y, 1.62, yaw), "size": {"x": 0.24, "y": 0.24, "z": 0.24},
                                 "color": _color("beige")}]})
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

    def add_episode(self, episode: dict, frames: dict, labels: list, spec, occupancy) -> None:
        """One episode: its row, its frame columns (rgb, x, y, yaw, action), labels per step,
        the scene it ran in and (occ, x0, y0, cell) of its map."""
        t0 = self.clock_ns + wk.EPISODE_GAP_NS
        stamp = _time(t0)
        h = float(episode["camera_height"])
        self._put(wk.TOPIC_SCENE, t0, {"deletions": [{"timestamp": stamp, "type": 1, "id": ""}],
                                       "entities": scene_entities(spec, stamp)})
        occ, x0, y0, cell = occupancy
        self._put(wk.TOPIC_MAP, t0, occupancy_grid(occ, x0, y0, cell, stamp))
        self._put(wk.TOPIC_PLAN, t0, {"timestamp": stamp, "frame_id": wk.FRAME_WORLD,
                                      "poses": [_pose(x, y, 0.0, yaw) for x, y, yaw in
                                                zip(frames["x"], frames["y"], frames["yaw"])]})
        n = len(frames["step"])
        tracks = json.loads(episode.get("goal") or "{}").get("tracks") if episode.get("task") == "follow" else None
        for t in range(n):
            ts_ns = t0 + t * wk.STEP_NS
            st = _time(ts_ns)
            if tracks:
                self._put(wk.TOPIC_HUMANS, ts_ns, {"deletions": [], "entities": human_entities(tracks, t, st)}, t)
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

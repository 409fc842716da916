"""A user's own MJCF scene plus a small JSON annotation -> SceneSpec.

The annotation names what the MJCF cannot: rooms and the objects text may refer to.

    {"rooms":   [{"id": "r0", "type": "kitchen", "polygon": [[0, 0], [4, 0], [4, 3], [0, 3]]}],
     "objects": [{"id": "chair_0", "category": "chair", "color": "red", "body": "chair1"},
                 {"id": "bed_0", "category": "bed", "color": "blue",
                  "position": [2.0, 1.5], "size": [1.6, 2.0, 0.6], "yaw": 0.0}]}

Every geom of the compiled MJCF becomes an obstacle of the navmap (as its world-aligned
bounding box), so the robot avoids whatever the user modelled. An object is placed either
by a `body` of the MJCF (its footprint is that body's geoms' bounding box) or by
`position` and `size` (width, depth, height in metres).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import cv2
import mujoco
import numpy as np

from datagen.errors import SceneError
from datagen.world.palette import COLORS
from datagen.world.spec import CATEGORIES, ROOM_TYPES, Part, Room, SceneObject, SceneSpec, q


def load(mjcf_path: str | Path, annotation_path: str | Path) -> SceneSpec:
    """Load and check a user scene; every problem raises SceneError naming the fix."""
    mjcf_path, annotation_path = Path(mjcf_path), Path(annotation_path)
    try:
        xml = mjcf_path.read_text()
    except OSError as e:
        raise SceneError(f"cannot read scene file {mjcf_path}: {e.strerror}") from None
    try:
        model = mujoco.MjModel.from_xml_string(xml)
    except Exception as e:  # mujoco raises ValueError with the parser's message
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise SceneError(f"scene file {mjcf_path} does not parse as MJCF: {first}") from None
    try:
        ann = json.loads(annotation_path.read_text())
    except OSError as e:
        raise SceneError(f"cannot read annotation {annotation_path}: {e.strerror}") from None
    except json.JSONDecodeError as e:
        raise SceneError(f"annotation {annotation_path} is not valid JSON: {e.msg} at line {e.lineno}") from None
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    rooms = _rooms(ann, annotation_path)
    parts, body_boxes = _obstacles(model, data)
    objects = _objects(ann, annotation_path, rooms, body_boxes)
    return SceneSpec(None, tuple(rooms), tuple(objects), (), tuple(parts), (), 2.6, str(mjcf_path), xml)


def _fail(path: Path, what: str) -> SceneError:
    return SceneError(f"annotation {path}: {what}")


def _rooms(ann, path: Path) -> list[Room]:
    if not isinstance(ann, dict) or not isinstance(ann.get("rooms"), list) or not ann["rooms"]:
        raise _fail(path, 'needs a non-empty "rooms" list of {"id", "type", "polygon"}')
    rooms = []
    for k, r in enumerate(ann["rooms"]):
        if not isinstance(r, dict):
            raise _fail(path, f"rooms[{k}] must be an object")
        rtype = r.get("type")
        if rtype not in ROOM_TYPES:
            raise _fail(path, f"rooms[{k}] has unknown room type {rtype!r}; use one of: {', '.join(ROOM_TYPES)}")
        poly = r.get("polygon")
        try:
            pts = tuple((q(x), q(y)) for x, y in poly)
        except (TypeError, ValueError):
            raise _fail(path, f"rooms[{k}].polygon must be a list of [x, y] points in metres") from None
        if len(pts) < 3 or not all(math.isfinite(v) for p in pts for v in p):
            raise _fail(path, f"rooms[{k}].polygon needs at least 3 finite points")
        rooms.append(Room(str(r.get("id", f"room{k}")), rtype, pts))
    return rooms


def _obstacles(model, data) -> tuple[list[Part], dict[str, tuple[float, float, float, float, float]]]:
    """Every non-plane geom as a world-aligned box; and each body's (x0, y0, x1, y1, top)."""
    parts, boxes = [], {}
    for g in range(model.ngeom):
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE:
            continue
        centre, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        rot = data.geom_xmat[g].reshape(3, 3)
        world_c = data.geom_xpos[g] + rot @ centre
        world_h = np.abs(rot) @ half
        parts.append(Part("box", tuple(q(v) for v in world_c), tuple(q(v) for v in world_h), 0.0, "gray", "plastic"))
        body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.geom_bodyid[g]))
        if body:
            lo, hi = world_c - world_h, world_c + world_h
            b = boxes.get(body)
            boxes[body] = (lo[0], lo[1], hi[0], hi[1], hi[2]) if b is None else (
                min(b[0], lo[0]), min(b[1], lo[1]), max(b[2], hi[0]), max(b[3], hi[1]), max(b[4], hi[2]))
    return parts, boxes


def _objects(ann, path: Path, rooms: list[Room], body_boxes) -> list[SceneObject]:
    objects = []
    for k, o in enumerate(ann.get("objects", [])):
        if not isinstance(o, dict):
            raise _fail(path, f"objects[{k}] must be an object")
        cat, color = o.get("category"), o.get("color", "gray")
        if cat not in CATEGORIES:
            raise _fail(path, f"objects[{k}] has unknown category {cat!r}; use one of: {', '.join(CATEGORIES)}")
        if color not in COLORS:
            raise _fail(path, f"objects[{k}] has unknown colour {color!r}; use one of: {', '.join(COLORS)}")
        if "body" in o:
            if o["body"] not in body_boxes:
                raise _fail(path, f"objects[{k}] names body {o['body']!r}, which has no geoms in the MJCF")
            x0, y0, x1, y1, top = body_boxes[o["body"]]
            pos, half, height, yaw = ((x0 + x1) / 2, (y0 + y1) / 2), ((x1 - x0) / 2, (y1 - y0) / 2), top, 0.0
        else:
            try:
                pos = (float(o["position"][0]), float(o["position"][1]))
                w, d, height = (float(v) for v in o["size"])
                half, yaw = (w / 2, d / 2), float(o.get("yaw", 0.0))
            except (KeyError, TypeError, ValueError, IndexError):
                raise _fail(path, f'objects[{k}] needs "body", or "position" [x, y] and "size" [w, d, h]') from None
        room = o.get("room")
        if room is None:
            room = next((r.id for r in rooms if cv2.pointPolygonTest(np.array(r.polygon, np.float32),
                                                                     (float(pos[0]), float(pos[1])), False) >= 0), None)
        if room not in {r.id for r in rooms}:
            raise _fail(path, f"objects[{k}] lies in no annotated room; add \"room\" or fix its position")
        objects.append(SceneObject(str(o.get("id", f"{cat}_{k}")), cat, room, color, str(o.get("material", "plastic")),
                                   (q(pos[0]), q(pos[1])), q(yaw), (q(half[0]), q(half[1])), q(height)))
    return objects

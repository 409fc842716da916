"""Pictures of a scene for people: a labelled top-down map and a few egocentric views.

`datagen scenes` calls `write_preview`; tests and docs use `draw_map` and `room_views`.
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np

from datagen.world import mjcf
from datagen.world.actions import Pose
from datagen.world.navmap import NavMap
from datagen.world.palette import rgba
from datagen.world.sim import Sim
from datagen.world.spec import SceneSpec

ROOM_TINTS = {
    "living room": (250, 226, 196), "kitchen": (206, 238, 206), "bedroom": (214, 214, 250),
    "bathroom": (196, 236, 250), "hallway": (230, 230, 230), "office": (246, 214, 236), "dining room": (250, 246, 196),
}


def _bgr(name: str) -> tuple[int, int, int]:
    r, g, b, _ = rgba(name)
    return int(b * 255), int(g * 255), int(r * 255)


def draw_map(spec: SceneSpec, navmap: NavMap, px_per_m: int = 60, poses: list[Pose] = ()) -> np.ndarray:
    """BGR top-down map: rooms by type, navigable area, walls, doors, objects in their colours."""
    x0, y0, x1, y1 = spec.bounds
    pad = 0.4
    w, h = int((x1 - x0 + 2 * pad) * px_per_m), int((y1 - y0 + 2 * pad) * px_per_m)
    img = np.full((h, w, 3), 255, np.uint8)

    def px(x, y):  # world -> image (y up)
        return int(round((x - x0 + pad) * px_per_m)), int(round((y1 + pad - y) * px_per_m))

    for room in spec.rooms:
        cv2.fillPoly(img, [np.array([px(*p) for p in room.polygon], np.int32)], ROOM_TINTS.get(room.type, (235, 235, 235)))
    # navigable area: the room tint darkened, looked up cell by cell for every map pixel
    rows, cols = np.indices((h, w))
    wx, wy = (cols + 0.5) / px_per_m + x0 - pad, y1 + pad - (rows + 0.5) / px_per_m
    fr = navmap.frame
    i = np.clip(((wy - fr.y0) / fr.cell).astype(int), 0, fr.shape[0] - 1)
    j = np.clip(((wx - fr.x0) / fr.cell).astype(int), 0, fr.shape[1] - 1)
    free = navmap.free[i, j]
    img[free] = (img[free] * 0.85).astype(np.uint8)
    for part in spec.structure:
        if part.material == "paint":
            x, y = part.pos[:2]
            hx, hy = part.size[:2]
            cv2.rectangle(img, px(x - hx, y - hy), px(x + hx, y + hy), (40, 40, 40), -1)
    for obj in sorted(spec.objects, key=lambda o: o.category != "rug"):
        poly = np.array([px(*p) for p in obj.footprint()], np.int32)
        if obj.category == "door":
            cv2.polylines(img, [poly], True, (0, 120, 255), 2)
            continue
        if obj.category == "rug":  # drawn see-through: things stand on rugs
            layer = img.copy()
            cv2.fillPoly(layer, [poly], _bgr(obj.color))
            img[:] = cv2.addWeighted(img, 0.6, layer, 0.4, 0)
            continue
        cv2.fillPoly(img, [poly], _bgr(obj.color))
        cv2.polylines(img, [poly], True, (0, 0, 0), 1)
    for obj in spec.objects:
        if obj.category in ("door", "rug"):
            continue
        cx, cy = px(*obj.pos)
        label = obj.category
        cv2.putText(img, label, (cx - 4 * len(label), cy + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.38, (255, 255, 255), 3, cv2.LINE_AA)
        cv2.putText(img, label, (cx - 4 * len(label), cy + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.38, (0, 0, 0), 1, cv2.LINE_AA)
    for room in spec.rooms:
        cx, cy = px(*room.center)
        xs = [p[0] for p in room.polygon]
        ys = [p[1] for p in room.polygon]
        tx, ty = px(min(xs) + 0.15, max(ys) - 0.15)
        text = f"{room.type} ({room.id})"
        cv2.putText(img, text, (tx, ty + 14), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (90, 40, 0), 1, cv2.LINE_AA)
    for k, pose in enumerate(poses):
        a = px(pose[0], pose[1])
        b = px(pose[0] + 0.5 * math.cos(pose[2]), pose[1] + 0.5 * math.sin(pose[2]))
        cv2.arrowedLine(img, a, b, (0, 0, 220), 2, tipLength=0.35)
        cv2.putText(img, str(k), (a[0] + 4, a[1] - 4), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 220), 2, cv2.LINE_AA)
    legend = f"seed {spec.seed}: {len(spec.rooms)} rooms, {len(spec.doors)} doors, navigable for r={navmap.radius:.2f} m (shaded)"
    cv2.putText(img, legend, (8, h - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    return img


def room_views(spec: SceneSpec, navmap: NavMap, count: int = 4) -> list[Pose]:
    """One viewpoint per room (largest rooms first): near a corner, looking at the room's centre."""
    rooms = sorted(spec.rooms, key=lambda r: -r.area)[:count]
    poses = []
    for room in rooms:
        cx, cy = room.center
        best, best_score = None, -math.inf
        ii, jj = np.nonzero(navmap.free & (navmap.rooms == spec.rooms.index(room)))
        for i, j in zip(ii[::7], jj[::7]):
            x, y = navmap.frame.to_world(i, j)
            score = math.hypot(x - cx, y - cy) + 2.0 * min(navmap.clear_m[i, j], 0.6)
            if score > best_score:
                best, best_score = (x, y), score
        if best is not None:
            poses.append(Pose(best[0], best[1], math.atan2(cy - best[1], cx - best[0])))
    return poses


def write_preview(spec: SceneSpec, out: Path, radius: float = 0.3, views: int = 4, width: int = 640,
                  height: int = 480, camera_height: float = 1.1) -> list[Path]:
    """Write scene.xml, scene.json, map.png and view_<k>.png into `out`; returns the paths."""
    out.mkdir(parents=True, exist_ok=True)
    navmap = NavMap.build(spec, radius)
    poses = room_views(spec, navmap, views)
    written = []
    (out / "scene.xml").write_text(mjcf.build(spec))
    (out / "scene.json").write_text(spec.to_json())
    written += [out / "scene.xml", out / "scene.json"]
    cv2.imwrite(str(out / "map.png"), draw_map(spec, navmap, poses=poses))
    written.append(out / "map.png")
    if poses:
        with Sim(spec, width, height) as sim:
            for k, pose in enumerate(poses):
                path = out / f"view_{k}.png"
                cv2.imwrite(str(path), cv2.cvtColor(sim.render(pose, camera_height), cv2.COLOR_RGB2BGR))
                written.append(path)
    return written


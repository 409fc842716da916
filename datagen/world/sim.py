"""The simulator: one compiled MuJoCo model per scene, an agent moved by the action model,
and an egocentric renderer on EGL with view-frustum culling.

Rendering dominates the pipeline's cost, and llvmpipe's cost grows with every drawn geom,
so `render()` first hides (geom group 5) every geom that cannot be seen: those whose
bounding sphere lies outside the camera frustum, and those of rooms that no chain of
in-frustum doorways connects to the camera's room (walls are opaque and full height, so
light reaches another room only through its doors). Both tests are conservative, so the
image is the same as without culling.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

os.environ.setdefault("MUJOCO_GL", "egl")

import cv2  # noqa: E402
import mujoco  # noqa: E402
from mujoco import gl_context  # noqa: E402
import numpy as np  # noqa: E402

from datagen.world import mjcf  # noqa: E402
from datagen.world.actions import Pose  # noqa: E402
from datagen.world.embodiment import HFOV_DEG, IMAGE_SIZE, OFFSCREEN_MAX, check_resolution  # noqa: E402
from datagen.world.humans import leg_offsets  # noqa: E402
from datagen.world.spec import SceneSpec  # noqa: E402

HIDDEN_GROUP = 5


_GL = None


def make_gl_current():
    """One headless OpenGL context per process, shared by every scene's Sim.

    `mujoco.Renderer` makes a new context per model, and llvmpipe then pays ~0.1 s of
    first-use setup per scene; with one context a new scene's MjrContext costs ~10 ms.
    """
    global _GL
    if _GL is None:
        _GL = gl_context.GLContext(*OFFSCREEN_MAX)
    _GL.make_current()
    return _GL


class Sim:
    """A scene compiled once; render egocentric frames for any pose and embodiment.

    Args:
        spec: the scene.
        width, height: image size in pixels.
        hfov_deg: horizontal field of view.
        cull: hide geoms outside the view frustum before drawing (same pixels, fewer geoms).
        xml: MJCF to compile instead of `mjcf.build(spec)` (a task may add bodies).
    """

    def __init__(self, spec: SceneSpec, width: int = IMAGE_SIZE[0], height: int = IMAGE_SIZE[1], hfov_deg: float = HFOV_DEG,
                 cull: bool = True, xml: str | None = None, humans: bool = False):
        check_resolution(width, height)
        self.spec = spec
        self.model = mujoco.MjModel.from_xml_string(xml if xml is not None else mjcf.build(spec, humans=humans))
        self.data = mujoco.MjData(self.model)
        self.width, self.height, self.cull = int(width), int(height), cull
        self.camera_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, mjcf.CAMERA)
        self.mocap_id = int(self.model.body_mocapid[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, mjcf.AGENT_BODY)])
        self.set_fov(hfov_deg)
        make_gl_current()
        self._context = mujoco.MjrContext(self.model, mujoco.mjtFontScale.mjFONTSCALE_50)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._context)
        self._scene = mujoco.MjvScene(self.model, maxgeom=self.model.ngeom + 100)
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = self.camera_id
        self.option = mujoco.MjvOption()
        for g in range(len(self.option.geomgroup)):
            self.option.geomgroup[g] = 0 if g == HIDDEN_GROUP else 1
        self._group = self.model.geom_group.copy()
        self._portals = _Portals(spec, self.model)
        self.camera_height = 1.0
        mujoco.mj_kinematics(self.model, self.data)
        self._moving = self.model.body_mocapid[self.model.geom_bodyid] >= 0
        self._corners = geom_corners(self.model, self.data)
        self._humans = self._human_index()
        self._parked = np.zeros(self.model.ngeom, bool)  # avatars not in this episode
        for key in self._humans:
            self._parked |= self._humans[key]["geoms"]

    def set_fov(self, hfov_deg: float) -> None:
        self.hfov = math.radians(hfov_deg)
        self.vfov = 2 * math.atan(math.tan(self.hfov / 2) * self.height / self.width)
        self.model.cam_fovy[self.camera_id] = math.degrees(self.vfov)

    def place_agent(self, pose: Pose, camera_height: float | None = None) -> None:
        if camera_height is not None:
            self.camera_height = float(camera_height)
        self.data.mocap_pos[self.mocap_id] = (pose[0], pose[1], self.camera_height)
        half = pose[2] / 2
        self.data.mocap_quat[self.mocap_id] = (math.cos(half), 0.0, 0.0, math.sin(half))
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)

    def visible(self, pose: Pose, camera_height: float | None = None) -> np.ndarray:
        """bool per geom: may any of it be seen from this pose?"""
        h = self.camera_height if camera_height is None else camera_height
        if self._moving.any():  # humans move: refresh their boxes (static ones never change)
            self._corners[self._moving] = geom_corners(self.model, self.data)[self._moving]
        eye = np.array([pose[0], pose[1], h])
        return self._portals.visible(self._corners, eye, self._frustum(pose, eye))

    def _frustum(self, pose: Pose, eye: np.ndarray) -> "Planes":
        """The near, left, right, bottom and top planes of the view, all through the eye."""
        c, s = math.cos(pose[2]), math.sin(pose[2])
        tx, ty = math.tan(self.hfov / 2), math.tan(self.vfov / 2)
        fwd, right, up = np.array([c, s, 0.0]), np.array([s, -c, 0.0]), np.array([0.0, 0.0, 1.0])
        normals = np.stack([fwd, fwd * tx - right, fwd * tx + right, fwd * ty - up, fwd * ty + up], axis=1)
        return Planes(normals, eye @ normals)

    def _human_index(self) -> dict:
        out = {}
        names = [mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, g) or "" for g in range(self.model.ngeom)]
        for g, n in enumerate(names):
            if n.startswith("human/"):
                key = n.split("/")[1]
                entry = out.setdefault(key, {"geoms": np.zeros(self.model.ngeom, bool), "mocap": {}})
                entry["geoms"][g] = True
        for key, entry in out.items():
            for part in ("body", "leg_l", "leg_r"):
                bid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, f"human/{key}/{part}")
                entry["mocap"][part] = int(self.model.body_mocapid[bid])
        return out

    def set_humans(self, states: dict) -> None:
        """Place avatars: key -> (x, y, yaw, gait phase rad). Avatars not named are parked
        out of sight. The legs swing about the hip with the phase."""
        self._parked[:] = False
        for key, entry in self._humans.items():
            if key not in states:
                self._parked |= entry["geoms"]
                for m in entry["mocap"].values():
                    self.data.mocap_pos[m] = mjcf.HUMAN_PARK
                continue
            x, y, yaw, phase = states[key]
            c, s = math.cos(yaw), math.sin(yaw)
            self.data.mocap_pos[entry["mocap"]["body"]] = (x, y, 0.0)
            self.data.mocap_quat[entry["mocap"]["body"]] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
            for part, side in (("leg_l", 1), ("leg_r", -1)):
                lateral, hip = leg_offsets(side)
                swing = 0.35 * math.sin(phase) * side
                m = entry["mocap"][part]
                self.data.mocap_pos[m] = (x - s * lateral, y + c * lateral, hip)
                qz = np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
                qy = np.array([math.cos(swing / 2), 0.0, math.sin(swing / 2), 0.0])
                q = np.empty(4)
                mujoco.mju_mulQuat(q, qz, qy)
                self.data.mocap_quat[m] = q

    def _groups(self, pose: Pose) -> None:
        shown = self.visible(pose) if self.cull else np.ones(self.model.ngeom, bool)
        self.model.geom_group[:] = np.where(shown & ~self._parked, self._group, HIDDEN_GROUP)

    def _draw(self, pose: Pose, camera_height: float | None) -> np.ndarray:
        """Place the agent, cull, draw, read back: uint8 HxWx3 in image row order."""
        self.place_agent(pose, camera_height)
        self._groups(pose)
        mujoco.mjv_updateScene(self.model, self.data, self.option, None, self._camera, mujoco.mjtCatBit.mjCAT_ALL,
                               self._scene)
        make_gl_current()  # another renderer in this process may have made its own context current
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._context)  # Sims share one GL context
        mujoco.mjr_render(self._rect, self._scene, self._context)
        out = np.empty((self.height, self.width, 3), np.uint8)
        mujoco.mjr_readPixels(out, None, self._rect, self._context)
        return np.ascontiguousarray(out[::-1])  # OpenGL rows run bottom-up

    def render(self, pose: Pose, camera_height: float | None = None) -> np.ndarray:
        """uint8 HxWx3 egocentric RGB at `pose`."""
        return self._draw(pose, camera_height)

    def object_of_geom(self) -> list[str | None]:
        """Object id of each geom (None for walls, floors, the agent)."""
        if not hasattr(self, "_geom_objects"):
            names = [mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, g) or "" for g in range(self.model.ngeom)]
            self._geom_objects = [n.split("/")[1] if n.startswith("obj/") else None for n in names]
        return self._geom_objects

    def segment(self, pose: Pose, camera_height: float | None = None) -> np.ndarray:
        """int32 HxW: the geom id seen at each pixel (-1 where nothing is). A second pass:
        render it small. Map ids to objects with `object_of_geom()`."""
        flags = (mujoco.mjtRndFlag.mjRND_SEGMENT, mujoco.mjtRndFlag.mjRND_IDCOLOR)
        for f in flags:
            self._scene.flags[f] = 1
        try:
            seg = self._draw(pose, camera_height).astype(np.int64)
        finally:
            for f in flags:
                self._scene.flags[f] = 0
        segid = seg[..., 0] + seg[..., 1] * 256 + seg[..., 2] * 65536 - 1
        lut = np.full(self._scene.ngeom + 1, -1, np.int32)
        for k in range(self._scene.ngeom):
            g = self._scene.geoms[k]
            if g.objtype == mujoco.mjtObj.mjOBJ_GEOM:
                lut[g.segid] = g.objid
        out = np.full(segid.shape, -1, np.int32)
        ok = (segid >= 0) & (segid < len(lut))
        out[ok] = lut[segid[ok]]
        return out

    def close(self) -> None:
        if self._context is not None:
            self._context.free()
            self._context = None

    def __enter__(self) -> "Sim":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@dataclass(frozen=True)
class Planes:
    """Half-spaces n . p >= offset (normals as columns), bounding what the camera may see."""

    normals: np.ndarray  # (3, K)
    offsets: np.ndarray  # (K,)

    def admit(self, corners: np.ndarray) -> np.ndarray:
        """bool per box (N, 8, 3): False where the box lies wholly outside one plane."""
        if len(corners) == 0:
            return np.zeros(0, bool)
        reach = (corners @ self.normals).max(axis=1) - self.offsets
        return (reach >= 0).all(axis=1)

    def add(self, normals: np.ndarray, offsets: np.ndarray) -> "Planes":
        return Planes(np.concatenate([self.normals, normals], axis=1), np.concatenate([self.offsets, offsets]))


class _Portals:
    """Which geoms a camera can see: those of its own room inside the view frustum, and those
    of rooms behind doorways inside the frustum narrowed to each doorway's opening (walls are
    opaque and full height, so another room is seen only through its doors).

    Scenes without rooms and doors (most user MJCF) keep the frustum test alone.
    """

    NEAR_WALL_M = 0.35  # a camera this close to a room's outline may see into it unnarrowed
    MAX_DEPTH = 4  # doorways in a chain; beyond, a room is not looked into

    def __init__(self, spec: SceneSpec, model: mujoco.MjModel):
        self.enabled = bool(spec.doors)
        if not self.enabled:
            return
        index = {r.id: k for k, r in enumerate(spec.rooms)}
        self.polygons = [np.array(r.polygon, np.float32) for r in spec.rooms]
        self.doors = [(index[d.rooms[0]], index[d.rooms[1]]) for d in spec.doors]
        self.openings = [_door_opening(d) for d in spec.doors]
        self.door_boxes = np.array([_door_box(d) for d in spec.doors])
        door_rooms = {f"door_{k}": self.doors[k] for k in range(len(spec.doors))}
        by_object = {o.id: o.room for o in spec.objects}
        per_room: list[list[int]] = [[] for _ in spec.rooms]
        everywhere = []
        for g in range(model.ngeom):
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
            kind, _, rest = name.partition("/")
            rooms: tuple[int, ...] = ()
            if kind == "structure" and spec.structure[int(rest)].room in index:
                rooms = (index[spec.structure[int(rest)].room],)
            elif kind == "obj":
                oid = rest.rpartition("/")[0]
                rooms = door_rooms.get(oid) or ((index[by_object[oid]],) if by_object.get(oid) in index else ())
            for k in rooms:
                per_room[k].append(g)
            if not rooms:
                everywhere.append(g)
        self.per_room = [np.array(g, np.int64) for g in per_room]
        self.everywhere = np.array(everywhere, np.int64)

    def camera_rooms(self, x: float, y: float) -> set[int]:
        return {k for k, poly in enumerate(self.polygons)
                if cv2.pointPolygonTest(poly, (float(x), float(y)), True) >= -self.NEAR_WALL_M}

    def visible(self, corners: np.ndarray, eye: np.ndarray, frustum: Planes) -> np.ndarray:
        if not self.enabled:
            return frustum.admit(corners)
        out = np.zeros(len(corners), bool)
        out[self.everywhere] = frustum.admit(corners[self.everywhere])
        start = self.camera_rooms(eye[0], eye[1])
        stack = [(room, frustum, (), 0) for room in start]
        for room in start:
            idx = self.per_room[room]
            out[idx] |= frustum.admit(corners[idx])
        while stack:
            room, planes, used, depth = stack.pop()
            if depth >= self.MAX_DEPTH:
                continue
            for k, (a, b) in enumerate(self.doors):
                if room not in (a, b) or k in used:
                    continue
                other = b if room == a else a
                if other in start or not planes.admit(self.door_boxes[k][None])[0]:
                    continue
                narrowed = planes.add(*_planes_through(eye, self.openings[k]))
                idx = self.per_room[other]
                out[idx] |= narrowed.admit(corners[idx])
                stack.append((other, narrowed, used + (k,), depth + 1))
        return out


def _planes_through(eye: np.ndarray, opening: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The four planes through the eye and the edges of a doorway's opening, facing inward."""
    a = opening - eye  # (4, 3) rays to the corners
    b = np.roll(a, -1, axis=0)
    normals = np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                        a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)
    inward = normals @ (opening.mean(axis=0) - eye)
    normals = np.where(inward[:, None] < 0, -normals, normals).T
    return normals, eye @ normals


_SIGNS = np.array([(sx, sy, sz) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], np.float64)


def geom_corners(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """(ngeom, 8, 3) world corners of each geom's bounding box (cylinders and spheres boxed)."""
    size = model.geom_size.copy()
    box = model.geom_type == mujoco.mjtGeom.mjGEOM_BOX
    cyl = np.isin(model.geom_type, (mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_CAPSULE))
    sph = model.geom_type == mujoco.mjtGeom.mjGEOM_SPHERE
    half = np.repeat(model.geom_rbound[:, None], 3, axis=1)  # other shapes: their bounding sphere
    half[box] = size[box]
    half[cyl] = np.stack([size[cyl, 0], size[cyl, 0], size[cyl, 1] + (model.geom_type[cyl] == 3) * size[cyl, 0]], 1)
    half[sph] = size[sph, :1].repeat(3, axis=1)
    local = _SIGNS[None, :, :] * half[:, None, :]
    rot = data.geom_xmat.reshape(-1, 3, 3)
    return data.geom_xpos[:, None, :] + np.einsum("gij,gkj->gki", rot, local)


def _door_opening(door) -> np.ndarray:
    """The 4 corners of a doorway's gap in the wall's centre plane (jambs included), in order."""
    half = door.width / 2 + 0.05
    (cx, cy), top = door.center, 2.1
    if door.axis == "x":
        a, b = (cx - half, cy), (cx + half, cy)
    else:
        a, b = (cx, cy - half), (cx, cy + half)
    return np.array([(*a, 0.0), (*b, 0.0), (*b, top), (*a, top)])


def _door_box(door) -> np.ndarray:
    """Corners of a doorway's opening (the wall's thickness deep, 2.1 m high)."""
    along, across = door.width / 2 + 0.05, 0.08
    hx, hy = (along, across) if door.axis == "x" else (across, along)
    return np.array([(door.center[0] + sx * hx, door.center[1] + sy * hy, z)
                     for sx in (-1, 1) for sy in (-1, 1) for z in (0.0, 2.1)])

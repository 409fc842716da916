"""SceneSpec -> MJCF text, built piece by piece with ElementTree.

Every object is its own body named `obj/<id>` so renders can be segmented and geoms culled
per object; walls, floors and ceilings sit in a `structure` body. The agent is a mocap body
carrying the egocentric camera at its origin (the simulator sets its height per episode).
Shadows are off: they cost 3-4x on a software renderer. Room is left in the worldbody for
bodies a task adds later (the humans of a following episode).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from datagen.world.embodiment import OFFSCREEN_MAX
from datagen.world.humans import AVATARS, avatar_parts
from datagen.world.palette import FLOORS, MATERIALS, WALL_PAINTS, rgba
from datagen.world.spec import Part, SceneSpec

AGENT_BODY = "agent"
CAMERA = "egocentric"


def _fmt(values) -> str:
    return " ".join(f"{float(v):.6g}" for v in values)


def _name(text: str) -> str:
    return text.replace(" ", "_")


def material_name(part: Part) -> str:
    if part.material == "floor":
        return f"floor/{_name(part.color)}"
    if part.material == "paint":
        return f"paint/{_name(part.color)}"
    return f"mat/{_name(part.color)}/{part.material}"


def _assets(root: ET.Element, parts: list[Part]) -> None:
    asset = ET.SubElement(root, "asset")
    seen: set[str] = set()
    for part in parts:
        name = material_name(part)
        if name in seen:
            continue
        seen.add(name)
        if part.material == "floor":
            f = FLOORS[part.color]
            ET.SubElement(asset, "texture", name=f"tex/{name}", type="2d", builtin=f["builtin"], width="128", height="128",
                          rgb1=_fmt(f["rgb1"]), rgb2=_fmt(f["rgb2"]), mark="random", random="0.04",
                          markrgb=_fmt(c * 0.8 for c in f["rgb2"]))
            ET.SubElement(asset, "material", name=name, texture=f"tex/{name}", texrepeat=_fmt(f["repeat"]),
                          texuniform="true", specular="0.15", shininess="0.2")
        elif part.material == "paint":
            c = WALL_PAINTS[part.color]
            ET.SubElement(asset, "texture", name=f"tex/{name}", type="2d", builtin="flat", width="64", height="64",
                          rgb1=_fmt(c), rgb2=_fmt(c), mark="random", random="0.03", markrgb=_fmt(v * 0.9 for v in c))
            ET.SubElement(asset, "material", name=name, texture=f"tex/{name}", texrepeat="2 2", texuniform="true",
                          specular="0.05", shininess="0.05")
        else:
            spec, shine = MATERIALS.get(part.material, (0.2, 0.2)) if part.material != "ceiling" else (0.0, 0.0)
            extra = {"emission": "0.6"} if part.material == "ceiling" else {}  # lights hang below it
            ET.SubElement(asset, "material", name=name, rgba=_fmt(rgba(part.color)), specular=f"{spec}",
                          shininess=f"{shine}", **extra)


def _geom(parent: ET.Element, name: str, part: Part) -> None:
    attrs = {"name": name, "type": part.shape, "size": _fmt(part.size), "pos": _fmt(part.pos),
             "material": material_name(part), "contype": "0", "conaffinity": "0"}
    if part.yaw:
        attrs["euler"] = _fmt((0.0, 0.0, part.yaw))
    ET.SubElement(parent, "geom", attrs)


def agent_body(parent: ET.Element) -> None:
    """The mocap body that carries the egocentric camera (looking along the body's +x)."""
    body = ET.SubElement(parent, "body", name=AGENT_BODY, mocap="true", pos="0 0 1")
    ET.SubElement(body, "camera", name=CAMERA, pos="0 0 0", xyaxes="0 -1 0 0 0 1", fovy="90")


def visual(root: ET.Element) -> None:
    vis = ET.SubElement(root, "visual")
    ET.SubElement(vis, "global", offwidth=str(OFFSCREEN_MAX[0]), offheight=str(OFFSCREEN_MAX[1]), fovy="90")
    # No shadows and no multisampling: each costs 2-4x on llvmpipe at 224x224. One quad per
    # box face: lighting is per vertex either way and finer faces cost ~1.7x for no visible gain.
    ET.SubElement(vis, "quality", shadowsize="0", offsamples="0", numquads="1")
    ET.SubElement(vis, "headlight", ambient="0.32 0.32 0.32", diffuse="0.28 0.28 0.28", specular="0.02 0.02 0.02")
    ET.SubElement(vis, "map", znear="0.002", zfar="60")


HUMAN_PARK = (0.0, 0.0, -20.0)  # where avatars not in an episode wait, always hidden


def human_bodies(world: ET.Element) -> None:
    """The 8 avatars, each a body mocap plus two leg mocaps (see humans.py)."""
    for a in AVATARS:
        for name, parts in avatar_parts(a).items():
            body = ET.SubElement(world, "body", name=f"human/{a.key}/{name}", mocap="true", pos=_fmt(HUMAN_PARK))
            for k, part in enumerate(parts):
                _geom(body, f"human/{a.key}/{name}/{k}", part)


def build(spec: SceneSpec, humans: bool = False) -> str:
    """The MJCF of a scene: generated scenes from their parts, user scenes with the agent
    added; with `humans`, the 8 avatars too (a following episode's scene)."""
    if spec.user_mjcf is not None:
        return _augment_user(spec, humans)
    root = ET.Element("mujoco", model=f"datagen-scene-{spec.seed}")
    ET.SubElement(root, "compiler", angle="radian")
    visual(root)
    all_parts = list(spec.structure) + [p for o in spec.objects for p in o.parts]
    if humans:
            all_parts += [p for a in AVATARS for parts in avatar_parts(a).values() for p in parts]
    _assets(root, all_parts)
    world = ET.SubElement(root, "worldbody")
    for k, light in enumerate(spec.lights):
        ET.SubElement(world, "light", name=f"light{k}", pos=_fmt(light.pos), dir="0 0 -1", directional="false",
                      diffuse=_fmt([light.diffuse] * 3), specular="0.05 0.05 0.05", attenuation="1 0.05 0.02",
                      cutoff="90", exponent="1", castshadow="false")
    structure = ET.SubElement(world, "body", name="structure")
    for k, part in enumerate(spec.structure):
        _geom(structure, f"structure/{k}", part)
    for obj in spec.objects:
        body = ET.SubElement(world, "body", name=f"obj/{obj.id}")
        for k, part in enumerate(obj.parts):
            _geom(body, f"obj/{obj.id}/{k}", part)
    agent_body(world)
    if humans:
        human_bodies(world)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode")


def _augment_user(spec: SceneSpec, humans: bool = False) -> str:
    """A user's MJCF with our camera body and renderer settings added (their geoms untouched)."""
    root = ET.fromstring(spec.user_mjcf)
    if root.find("visual") is None:
        visual(root)
    world = root.find("worldbody")
    if world is None:
        world = ET.SubElement(root, "worldbody")
    if world.find("light") is None:
        ET.SubElement(world, "light", name="datagen_sun", pos="0 0 5", dir="0 0 -1", directional="true",
                      diffuse="0.6 0.6 0.6", castshadow="false")
    agent_body(world)
    if humans:
        _assets(root, [p for a in AVATARS for parts in avatar_parts(a).values() for p in parts])
        human_bodies(world)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode")

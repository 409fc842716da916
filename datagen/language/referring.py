"""Referring expressions: name an object by the fewest attributes that single it out.

Order of attempts: category alone ("the couch"), colour ("the blue couch"), room ("the
chair in the kitchen"), colour and room, then a relation to a nearby object that is itself
unique ("the chair next to the bed"). An object that none of these singles out is
ambiguous and is not used as a landmark.
"""

from __future__ import annotations

from dataclasses import dataclass

from datagen.language.words import noun
from datagen.world.spec import SceneObject, SceneSpec

RELATION_M = 1.2
NOT_LANDMARKS = {"door", "rug"}


@dataclass(frozen=True)
class Reference:
    text: str  # "the blue couch"
    mentions: tuple[str, ...]  # object ids named in the text (the object, and a relatum)
    attributes: tuple[str, ...]  # which attributes were needed: "category", "color", "room", "relation"


def _colored(obj: SceneObject) -> str:
    if obj.category == "plant":
        return f"plant in the {obj.color} pot"
    return f"{obj.color} {noun(obj.category)}"


def _room_type(spec: SceneSpec, obj: SceneObject) -> str:
    return spec.room(obj.room).type


def refer(spec: SceneSpec, obj: SceneObject, _depth: int = 0) -> Reference | None:
    """The shortest unambiguous reference to `obj`, or None when it cannot be singled out."""
    same = [o for o in spec.objects if o.category == obj.category and o.id != obj.id]
    base = noun(obj.category)
    if not same:
        return Reference(f"the {base}", (obj.id,), ("category",))
    if all(o.color != obj.color for o in same):
        return Reference(f"the {_colored(obj)}", (obj.id,), ("category", "color"))
    room = _room_type(spec, obj)
    room_unique = sum(1 for r in spec.rooms if r.type == room) == 1
    if room_unique and all(_room_type(spec, o) != room for o in same):
        return Reference(f"the {base} in the {room}", (obj.id,), ("category", "room"))
    if room_unique and all(_room_type(spec, o) != room or o.color != obj.color for o in same):
        return Reference(f"the {_colored(obj)} in the {room}", (obj.id,), ("category", "color", "room"))
    if _depth == 0:
        near = sorted((o for o in spec.objects if o.category not in NOT_LANDMARKS and o.category != obj.category
                       and _gap(o, obj) <= RELATION_M), key=lambda o: (_gap(o, obj), o.id))
        for rel in near:
            # the relation singles obj out if no other object of its category is as close to rel
            if all(_gap(rel, o) > RELATION_M for o in same):
                rel_ref = refer(spec, rel, _depth=1)
                if rel_ref is not None:
                    return Reference(f"the {base} next to {rel_ref.text}", (obj.id, *rel_ref.mentions),
                                     ("category", "relation"))
    return None


def _gap(a: SceneObject, b: SceneObject) -> float:
    """Distance between two footprints (approximated by corner-to-footprint distances)."""
    return min(min(a.distance_to(*p) for p in b.footprint()), min(b.distance_to(*p) for p in a.footprint()),
               a.distance_to(*b.pos), b.distance_to(*a.pos))


def landmarks(spec: SceneSpec) -> dict[str, Reference]:
    """Every object that can serve as a landmark, with its reference."""
    out = {}
    for obj in spec.objects:
        if obj.category in NOT_LANDMARKS:
            continue
        ref = refer(spec, obj)
        if ref is not None:
            out[obj.id] = ref
    return out

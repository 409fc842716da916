"""What an instruction must keep when it is rephrased: its slots.

Objects with their colour and room, the ordered turn directions, the ordered counts, the
EQA wh-word and asked attribute, the follow target's description. A variant is accepted
only if its slots equal the original's (curated synonyms count as the same word:
couch/sofa, tv/television); both augmentation backends go through `check`.
"""

from __future__ import annotations

import re
from collections import Counter

from datagen.language.words import NUMBER_WORDS
from datagen.world.palette import COLORS

CATEGORIES = ("bed", "cabinet", "chair", "couch", "fridge", "lamp", "picture", "plant", "shelf", "sink", "table",
              "toilet", "tv", "rug", "door")
SYNONYMS = {"sofa": "couch", "television": "tv", "painting": "picture", "bookshelf": "shelf", "doorway": "door",
            "refrigerator": "fridge", "beds": "bed", "chairs": "chair", "tables": "table"}
ROOMS = ("bathroom", "bedroom", "dining room", "hallway", "kitchen", "living room", "office")
GARMENTS = ("t-shirt", "shirt", "dress", "pants", "skirt", "top", "hat", "bag")
WH = ("what", "which", "where", "how many", "who")
_COUNTS = {w: i for i, w in enumerate(NUMBER_WORDS)}
_WORD = re.compile(r"[a-z]+(?:-[a-z]+)?|\d+")


def tokens(text: str) -> list[str]:
    words = _WORD.findall(text.lower())
    return [SYNONYMS.get(w, w) for w in words]


def extract(text: str, families: tuple[str, ...] = ()) -> dict:
    """The slots of one instruction (comparable with ==): objects, colours, rooms, directions
    and counts, plus the `families` a task asks for ("question": wh-word and attribute;
    "person": who and what they wear)."""
    words = tokens(text)
    joined = " ".join(words)
    objects, colors = Counter(), Counter()
    for i, w in enumerate(words):
        if w in CATEGORIES:
            color = words[i - 1] if i > 0 and words[i - 1] in COLORS else ""
            objects[(color, w)] += 1
        if w in COLORS:
            colors[w] += 1
    rooms = Counter()
    for room in ROOMS:
        rooms[room] = len(re.findall(rf"\b{room}\b", joined))
    rooms = +rooms
    directions = []
    for i, w in enumerate(words):
        if w in ("left", "right"):
            directions.append(w)
        elif w == "around" or (w == "way" and i > 0 and words[i - 1] == "other"):
            directions.append("around")
    counts = [int(w) if w.isdigit() else _COUNTS[w] for w in words if w.isdigit() or w in _COUNTS and w != "zero"]
    out = {"objects": sorted(objects.items()), "colors": sorted(colors.items()), "rooms": sorted(rooms.items()),
           "directions": directions, "counts": counts}
    if "question" in families:
        wh = next((w for w in WH if re.search(rf"\b{w}\b", joined)), "")
        attribute = "color" if "color" in words or "colour" in words else "room" if "room" in words else ""
        out |= {"wh": wh, "attribute": attribute}
    if "person" in families:
        out |= {"person": sorted(w for w in words if w in ("man", "woman")),
                "garments": sorted(w for w in words if w in GARMENTS)}
    return out


def check(original: str, variant: str, families: tuple[str, ...] = (), seen: set[str] = frozenset()) -> str | None:
    """None if `variant` is an acceptable rephrasing of `original`, else the reason it is not."""
    v = variant.strip()
    if not v:
        return "empty"
    if _norm(v) == _norm(original):
        return "same_as_original"
    if _norm(v) in {_norm(s) for s in seen}:
        return "duplicate"
    a, b = extract(original, families), extract(v, families)
    for key in a:
        if a[key] != b[key]:
            return f"lost_{key}"
    return None


def _norm(text: str) -> str:
    return " ".join(_WORD.findall(text.lower()))

"""Eight described avatars built from primitives.

Each avatar is a distinct combination its description states (sex presentation, top and
its colour, trousers / skirt / dress colour, hat or bag), so "the man in a blue t-shirt
and black pants" is true of the render and singles him out. An avatar is three mocap
bodies (body, left leg, right leg) so legs can swing as it walks. Their walks are planned
in `experts/walks.py`.
"""

from __future__ import annotations

from dataclasses import dataclass

from datagen.world.spec import Part


def article(word: str) -> str:
    return "an" if word[:1] in "aeiou" else "a"


HUMAN_RADIUS_M = 0.25


@dataclass(frozen=True)
class Avatar:
    key: str
    sex: str  # "man" | "woman"
    top: str  # "t-shirt" | "shirt" | "dress" | "top"
    top_color: str
    bottom: str  # "pants" | "skirt" | "" (a dress covers both)
    bottom_color: str
    extra: str = ""  # "hat" | "bag" | ""
    extra_color: str = ""
    hair_color: str = "black"

    @property
    def description(self) -> str:
        s = f"{self.sex} in {article(self.top_color)} {self.top_color} {self.top}"
        if self.bottom:
            s += f" and {self.bottom_color} {self.bottom}"
        if self.extra:
            s += f" with {article(self.extra_color)} {self.extra_color} {self.extra}"
        return s

    def colors(self) -> dict[str, str]:
        """Part name -> colour name, for tests that look for the colours in the pixels."""
        out = {"top": self.top_color, "bottom": self.bottom_color or self.top_color}
        if self.extra:
            out[self.extra] = self.extra_color
        return out


AVATARS = (
    Avatar("a0", "man", "t-shirt", "blue", "pants", "black"),
    Avatar("a1", "woman", "dress", "yellow", "", "yellow", hair_color="brown"),
    Avatar("a2", "man", "shirt", "red", "pants", "gray", "hat", "black"),
    Avatar("a3", "woman", "shirt", "green", "pants", "blue", "bag", "brown", hair_color="brown"),
    Avatar("a4", "man", "shirt", "white", "pants", "brown", hair_color="brown"),
    Avatar("a5", "woman", "top", "purple", "skirt", "black", hair_color="black"),
    Avatar("a6", "man", "t-shirt", "orange", "pants", "blue", "hat", "red"),
    Avatar("a7", "woman", "shirt", "pink", "pants", "white", hair_color="beige"),
)

# skin and hair are scenery colours, not referred to
SKIN = "beige"


def avatar_parts(a: Avatar) -> dict[str, tuple[Part, ...]]:
    """Geoms per mocap body ('body', 'leg_l', 'leg_r'), in the body's frame (facing +x,
    origin on the floor under the body; legs hang from the hip at 0.85 m)."""
    hip = 0.85
    torso_top = 1.45
    body = [
        Part("box", (0.0, 0.0, (hip + torso_top) / 2), (0.11, 0.19, (torso_top - hip) / 2), 0.0, a.top_color, "fabric"),
        Part("sphere", (0.0, 0.0, 1.6), (0.11,), 0.0, SKIN, "plastic"),
        Part("sphere", (-0.02, 0.0, 1.65), (0.105,), 0.0, a.hair_color, "fabric"),
        Part("box", (0.0, 0.25, 1.12), (0.05, 0.05, 0.28), 0.0, a.top_color if a.top in ("shirt", "top") else SKIN, "fabric"),
        Part("box", (0.0, -0.25, 1.12), (0.05, 0.05, 0.28), 0.0, a.top_color if a.top in ("shirt", "top") else SKIN, "fabric"),
    ]
    if a.top == "dress":
        body.append(Part("cylinder", (0.0, 0.0, 0.62), (0.2, 0.24), 0.0, a.top_color, "fabric"))
    if a.bottom == "skirt":
        body.append(Part("cylinder", (0.0, 0.0, 0.7), (0.19, 0.16), 0.0, a.bottom_color, "fabric"))
    if a.extra == "hat":
        body.append(Part("cylinder", (0.0, 0.0, 1.76), (0.12, 0.05), 0.0, a.extra_color, "fabric"))
    if a.extra == "bag":
        body.append(Part("box", (-0.17, 0.0, 1.1), (0.06, 0.14, 0.18), 0.0, a.extra_color, "leather"))
    leg_color = a.bottom_color if a.bottom == "pants" else SKIN
    leg = lambda: (Part("box", (0.0, 0.0, -hip / 2), (0.07, 0.07, hip / 2), 0.0, leg_color, "fabric"),)  # noqa: E731
    return {"body": tuple(body), "leg_l": leg(), "leg_r": leg()}


def leg_offsets(side: int) -> tuple[float, float]:
    """(lateral offset m, hip height m) of a leg's mocap body: left is +y."""
    return (0.1 * side, 0.85)

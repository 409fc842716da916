"""Named colours and materials, so text can say "the blue couch" and mean what is drawn.

Colour names are few and far apart in RGB so that a person (and a colour check on the
rendered pixels) agrees with the name.
"""

from __future__ import annotations

# Object colours: name -> linear RGB in [0, 1]. Chosen to stay distinct under room lighting.
COLORS: dict[str, tuple[float, float, float]] = {
    "red": (0.78, 0.10, 0.10),
    "orange": (0.92, 0.45, 0.08),
    "yellow": (0.92, 0.80, 0.12),
    "green": (0.15, 0.60, 0.20),
    "blue": (0.12, 0.28, 0.80),
    "purple": (0.45, 0.18, 0.62),
    "pink": (0.92, 0.50, 0.65),
    "brown": (0.45, 0.27, 0.12),
    "black": (0.06, 0.06, 0.06),
    "white": (0.92, 0.92, 0.90),
    "gray": (0.50, 0.50, 0.50),
    "beige": (0.85, 0.76, 0.58),
}

# Wall paints and floor finishes are scenery, not referred to by colour.
WALL_PAINTS: dict[str, tuple[float, float, float]] = {
    "white": (0.88, 0.87, 0.84),
    "cream": (0.90, 0.85, 0.72),
    "pale gray": (0.72, 0.73, 0.74),
    "pale blue": (0.68, 0.78, 0.86),
    "pale green": (0.72, 0.82, 0.70),
    "sand": (0.82, 0.74, 0.60),
}

FLOORS: dict[str, dict] = {
    # builtin MuJoCo textures, generated at compile time (no image files)
    "oak planks": {"builtin": "checker", "rgb1": (0.55, 0.38, 0.22), "rgb2": (0.50, 0.34, 0.19), "repeat": (2, 8)},
    "walnut planks": {"builtin": "checker", "rgb1": (0.36, 0.24, 0.14), "rgb2": (0.32, 0.21, 0.12), "repeat": (2, 8)},
    "white tiles": {"builtin": "checker", "rgb1": (0.86, 0.86, 0.84), "rgb2": (0.76, 0.76, 0.75), "repeat": (5, 5)},
    "gray tiles": {"builtin": "checker", "rgb1": (0.55, 0.56, 0.58), "rgb2": (0.45, 0.46, 0.48), "repeat": (4, 4)},
    "blue carpet": {"builtin": "flat", "rgb1": (0.30, 0.36, 0.50), "rgb2": (0.25, 0.30, 0.44), "repeat": (3, 3)},
    "beige carpet": {"builtin": "flat", "rgb1": (0.72, 0.65, 0.52), "rgb2": (0.66, 0.59, 0.47), "repeat": (3, 3)},
}

# Materials: name -> (specular, shininess). Fabric is matte, metal shiny.
MATERIALS: dict[str, tuple[float, float]] = {
    "fabric": (0.05, 0.05),
    "leather": (0.3, 0.4),
    "wood": (0.15, 0.2),
    "metal": (0.7, 0.8),
    "plastic": (0.35, 0.5),
    "ceramic": (0.5, 0.7),
    "foliage": (0.05, 0.1),
}


def rgba(name: str) -> tuple[float, float, float, float]:
    """RGBA of an object colour, a wall paint or the fixed part colours below."""
    for table in (COLORS, WALL_PAINTS, FIXED):
        if name in table:
            return (*table[name], 1.0)
    raise KeyError(f"unknown colour {name!r}")


# Colours of parts that are never referred to by name (screens, leaves, legs).
FIXED: dict[str, tuple[float, float, float]] = {
    "screen": (0.02, 0.02, 0.03),
    "leaf": (0.16, 0.45, 0.16),
    "steel": (0.62, 0.63, 0.65),
    "dark wood": (0.30, 0.19, 0.10),
    "light wood": (0.70, 0.55, 0.36),
    "porcelain": (0.95, 0.95, 0.95),
    "frame": (0.93, 0.92, 0.88),
    "ceiling": (0.94, 0.94, 0.93),
    "lampshade": (0.98, 0.95, 0.85),
}

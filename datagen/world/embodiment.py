"""The robot of one episode as a plain record: camera height, body radius, field of view and
image size, with the paper's defaults. No renderer here, so planners and configs can use it
without loading MuJoCo."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from datagen.errors import ConfigError

CAMERA_HEIGHT_M = (0.88, 1.25)  # drawn per episode (VLN-CE)
RADIUS_M = (0.1, 0.3)  # drawn per episode; a recipe may raise the top towards the paper's 0.6
HFOV_DEG = 90.0
IMAGE_SIZE = (224, 224)  # width, height
OFFSCREEN_MAX = (1280, 960)  # the largest frame the offscreen buffer holds (width, height)


@dataclass(frozen=True)
class Embodiment:
    camera_height: float
    radius: float
    hfov_deg: float = HFOV_DEG
    width: int = IMAGE_SIZE[0]
    height: int = IMAGE_SIZE[1]

    @classmethod
    def sample(cls, rng: np.random.Generator, width: int = IMAGE_SIZE[0], height: int = IMAGE_SIZE[1],
               camera_height=CAMERA_HEIGHT_M, radius=RADIUS_M, hfov_deg: float = HFOV_DEG) -> "Embodiment":
        """Draw the episode's embodiment; each range may be a number or a (lo, hi) pair."""
        def draw(v):
            return float(v) if np.isscalar(v) else float(rng.uniform(v[0], v[1]))
        return cls(round(draw(camera_height), 4), round(draw(radius), 4), float(hfov_deg), int(width), int(height))

    @property
    def vfov_deg(self) -> float:
        return math.degrees(2 * math.atan(math.tan(math.radians(self.hfov_deg) / 2) * self.height / self.width))

    def intrinsics(self) -> tuple[float, float, float, float]:
        """(fx, fy, cx, cy) in pixels of the pinhole camera."""
        fx = self.width / 2 / math.tan(math.radians(self.hfov_deg) / 2)
        return fx, fx, self.width / 2, self.height / 2


def check_resolution(width: int, height: int) -> None:
    if not (16 <= width <= OFFSCREEN_MAX[0] and 16 <= height <= OFFSCREEN_MAX[1]):
        raise ConfigError(f"resolution {width}x{height} is out of range: width 16-{OFFSCREEN_MAX[0]}, "
                          f"height 16-{OFFSCREEN_MAX[1]}")

"""datagen: a dataset factory for video vision-language-action navigation models."""

import os as _os

# MuJoCo picks its OpenGL platform when it is first imported: default to headless EGL.
_os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"

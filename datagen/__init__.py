"""datagen: a dataset factory for video vision-language-action navigation models."""

import os as _os

# MuJoCo picks its OpenGL platform when it is first imported: default to headless EGL.
_os.environ.setdefault("MUJOCO_GL", "egl")
# Mesa llvmpipe: rasterize in the rendering thread itself. With one extra rasterizer thread
# the caller idles while it works (a process then reaches 0.7 of one core); the pixels are
# the same for any thread count (tested), and processes, not threads, give the parallelism.
_os.environ.setdefault("LP_NUM_THREADS", "0")

__version__ = "0.1.0"

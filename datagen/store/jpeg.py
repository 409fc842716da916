"""JPEG, the one image encoding of the data contract: encode on the way in, decode on the way
out, both through OpenCV so every reader sees the writer's pixels."""

from __future__ import annotations

import cv2
import numpy as np

from datagen.errors import StoreError


def encode_jpeg(rgb: np.ndarray, quality: int) -> bytes:
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise RuntimeError("JPEG encoding failed")
    return buf.tobytes()


_RGB = getattr(cv2, "IMREAD_COLOR_RGB", None)  # OpenCV >= 4.10 decodes straight to RGB


def decode_jpeg(data: bytes, where: str, out: np.ndarray | None = None) -> np.ndarray:
    """JPEG bytes -> uint8 HxWx3 RGB (into `out` when given)."""
    buf = np.frombuffer(data, np.uint8)
    img = cv2.imdecode(buf, _RGB) if _RGB is not None else cv2.imdecode(buf, cv2.IMREAD_COLOR)
    if img is None:
        raise StoreError(f"{where}: a frame is not a decodable JPEG; run `datagen validate` on the dataset")
    if _RGB is None:
        img = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
    if out is None:
        return img
    if out.shape != img.shape:
        raise StoreError(f"{where}: frames of one episode differ in size")
    out[...] = img
    return out

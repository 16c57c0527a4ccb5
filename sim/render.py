"""Offscreen pictures of the twin, rendered by MuJoCo and written as PNG."""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import BinaryIO

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import png  # noqa: E402

from sim.twin import Twin  # noqa: E402


def render(twin: Twin, camera: str = "teaser", width: int = 960, height: int = 720) -> np.ndarray:
    """An RGB image (height, width, 3) of the twin's current physics state."""
    mujoco.mj_forward(twin.model, twin.data)
    with mujoco.Renderer(twin.model, height, width) as renderer:
        renderer.update_scene(twin.data, camera=camera)
        return renderer.render().copy()


def write_png(image: np.ndarray, out: BinaryIO) -> None:
    """An RGB image (height, width, 3) as PNG into a binary stream."""
    h, w, _ = image.shape
    png.Writer(w, h, greyscale=False).write(out, image.reshape(h, w * 3).tolist())


def save_png(image: np.ndarray, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as f:
        write_png(image, f)
    return path


def png_bytes(image: np.ndarray) -> bytes:
    """An RGB image as the bytes of a PNG file (for a database column)."""
    out = io.BytesIO()
    write_png(image, out)
    return out.getvalue()

"""Offscreen pictures of the twin, rendered by MuJoCo and written as PNG."""

from __future__ import annotations

import os
from pathlib import Path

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


def save_png(image: np.ndarray, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    h, w, _ = image.shape
    with path.open("wb") as f:
        png.Writer(w, h, greyscale=False).write(f, image.reshape(h, w * 3).tolist())
    return path

"""The toy family registered as a vendor would ship it: a distribution's dist-info folder whose entry_points.txt
names it under `meco.families`, found on sys.path (in this process) or on PYTHONPATH (in a subprocess)."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from sim.families import load, refresh
from sim.runner import Cell

REPO = Path(__file__).resolve().parents[2]


def write_distribution(root: Path, name: str, entry_points: dict[str, str]) -> Path:
    """A minimal installed distribution in `root`: METADATA and an entry_points.txt of `meco.families`."""
    info = root / f"{name.replace('-', '_')}-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
    lines = "".join(f"{k} = {v}\n" for k, v in entry_points.items())
    (info / "entry_points.txt").write_text(f"[meco.families]\n{lines}")
    return root


@pytest.fixture(scope="session")
def toy_dist(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_distribution(tmp_path_factory.mktemp("toy_dist"), "meco-toy-family",
                              {"toy": "tests.families.toy:Toy"})


@pytest.fixture(scope="session")
def toy_env(toy_dist: Path) -> dict[str, str]:
    """The environment of a subprocess that finds the toy family: the distribution and the repo on PYTHONPATH."""
    path = os.pathsep.join([str(toy_dist), str(REPO), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return {**os.environ, "PYTHONPATH": path, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}


@pytest.fixture(scope="module")
def toy_registered(toy_dist: Path) -> Iterator[None]:
    """The toy family in this process's registry while the module's tests run, and gone afterwards."""
    sys.path.insert(0, str(toy_dist))
    refresh()
    try:
        yield
    finally:
        sys.path.remove(str(toy_dist))
        refresh()


@pytest.fixture
def toy(cells, toy_registered) -> Cell:  # noqa: ANN001
    """The toy family's cell (one per session), reset to the scene of seed 0."""
    if "toy" not in cells:
        cells["toy"] = Cell(load("toy"))
    cell = cells["toy"]
    cell.reset(cell.family.sample(0))
    return cell

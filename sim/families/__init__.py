"""The registry of task families: `ALL` by name and `load(name)`; registering a family tests it."""

from __future__ import annotations

from sim.errors import UnknownName
from sim.families.family import Family
from sim.families.pack_grocery import PackGrocery
from sim.families.sort_cubes import SortCubes

ALL: dict[str, type[Family]] = {f.name: f for f in (SortCubes, PackGrocery)}


def load(name: str) -> Family:
    """A family by name; an unknown name lists the known ones."""
    try:
        return ALL[name]()
    except KeyError:
        raise UnknownName("family", name, list(ALL)) from None


__all__ = ["ALL", "Family", "load"]

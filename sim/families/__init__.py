"""The registry of task families: `ALL` by name and `load(name)`; registering a family tests it.

Families are the built-in ones and those other packages register under the entry point group `meco.families`
(each entry point names a Family subclass, e.g. `toy = vendor_cell.toy:Toy` in its entry_points.txt), so a cell
vendor ships a family as its own package. Entry points are read once per process; `refresh()` reads them again
(after a distribution was put on sys.path)."""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Mapping
from functools import cache
from importlib.metadata import entry_points

from sim.errors import MecoError, UnknownName
from sim.families.family import Family

ENTRY_POINT_GROUP = "meco.families"
# Named like entry points and loaded on first use, like them: importing the registry loads no family module and no
# MuJoCo.
BUILT_IN = {"sort_cubes": "sim.families.sort_cubes:SortCubes", "pack_grocery": "sim.families.pack_grocery:PackGrocery",
            "move_rope": "sim.families.move_rope:MoveRope", "make_sandwich": "sim.families.make_sandwich:MakeSandwich",
            "sweep_floor": "sim.families.sweep_floor:SweepFloor",
            "arrange_cabinet": "sim.families.arrange_cabinet:ArrangeCabinet"}


class FamilyRegistrationError(MecoError):
    """An entry point of `meco.families` that does not name a usable Family subclass."""


@cache
def registered() -> dict[str, type[Family]]:
    """The built-in families, then every entry point family, by name."""
    out: dict[str, type[Family]] = {}
    for name, target in BUILT_IN.items():
        module, _, attr = target.partition(":")
        out[name] = getattr(importlib.import_module(module), attr)
    for ep in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
        cls = ep.load()
        if not (isinstance(cls, type) and issubclass(cls, Family)):
            raise FamilyRegistrationError(f"entry point {ep.name} = {ep.value} of {ENTRY_POINT_GROUP} is not a "
                                          "Family subclass")
        if cls.name != ep.name:
            raise FamilyRegistrationError(f"entry point {ep.name} = {ep.value} names the family {cls.name!r}; "
                                          "the entry point must be named like its family")
        if out.get(cls.name, cls) is not cls:
            raise FamilyRegistrationError(f"entry point {ep.name} = {ep.value}: a family {cls.name!r} is "
                                          "already registered")
        out[cls.name] = cls
    return out


def refresh() -> None:
    """Forget the entry points read so far; the next look-up reads them again."""
    registered.cache_clear()
    importlib.invalidate_caches()  # importlib.metadata caches the directory listings of sys.path


class _Registry(Mapping[str, type[Family]]):
    """`ALL`: a read-only view of `registered()`, so it includes entry point families and follows `refresh()`."""

    def __getitem__(self, name: str) -> type[Family]:
        return registered()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(registered())

    def __len__(self) -> int:
        return len(registered())


ALL: Mapping[str, type[Family]] = _Registry()


def load(name: str) -> Family:
    """A family by name; an unknown name lists the known ones."""
    try:
        return ALL[name]()
    except KeyError:
        raise UnknownName("family", name, list(ALL)) from None


__all__ = ["ALL", "BUILT_IN", "ENTRY_POINT_GROUP", "Family", "FamilyRegistrationError", "load", "refresh"]

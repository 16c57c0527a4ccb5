"""One error root per layer: every error the twin, the engine and the service raise on purpose is a MecoError
(sim/errors.py), every error of the SDK and the clients a ClientError (clients/sdk.py)."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import clients
import service
import sim
import worker
from clients.sdk import ClientError
from sim.errors import MecoError

ELSEWHERE = ("clients.examples.",)  # a user's own controller, written as a user would: the SDK's errors only


def _errors(package) -> list[type]:  # noqa: ANN001
    found = []
    for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
        if info.name.startswith(ELSEWHERE) or info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        found += [c for _, c in inspect.getmembers(module, inspect.isclass)
                  if issubclass(c, Exception) and c.__module__ == module.__name__]
    return found


def test_every_error_of_ours_has_its_layers_root() -> None:
    below = [c for p in (sim, worker, service) for c in _errors(p)]
    assert len(below) >= 8 and [c.__qualname__ for c in below if not issubclass(c, MecoError)] == []
    above = _errors(clients)
    assert len(above) >= 6 and [c.__qualname__ for c in above if not issubclass(c, ClientError)] == []

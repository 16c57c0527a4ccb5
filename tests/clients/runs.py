"""What the benchmark tests that compare runs share: the fields a task must end with alike on two runs, embedded
services in data dirs of their own, and a log that stops a run at a chosen step."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from cli.stores import seeded
from clients.runlog import RunLog
from clients.sdk import MeCoClient
from tests.embedded import running_service

SAME = ("family", "scenario", "method", "pair", "success", "source", "llm_calls", "prompt_tokens",
        "completion_tokens", "score", "verdict")  # not ids: each service names its entries


def rows(tasks: list[dict[str, Any]]) -> list[tuple[Any, ...]]:
    """A run's tasks as what must be equal between two runs of the same tasks, in one order."""
    return sorted(tuple(t[f] for f in SAME) for t in tasks)


def services(folder: Path, standin_url: str, **overrides: Any
             ) -> tuple[Callable[[str], Path], Callable[..., Any]]:
    """`path(name)`, a service's data dir under `folder`, and `service(name, copy_of=None)`, a context manager of
    an admin's client of the embedded service in it (started from `copy_of`'s kept store, if given)."""
    def path(name: str) -> Path:
        (folder / name).mkdir(parents=True, exist_ok=True)
        return folder / name

    @contextmanager
    def service(name: str, copy_of: str | None = None) -> Iterator[MeCoClient]:
        with running_service(seeded(path, name, copy_of), standin_url, **overrides) as svc, \
                MeCoClient(svc.url, svc.admin_key) as client:
            yield client

    return path, service


class Stop(Exception):
    """A stop in mid-run, at the step a StoppingLog was told."""


def stopping_log(at: Callable[[str, tuple[Any, ...]], bool]) -> type[RunLog]:
    """A RunLog that raises Stop right after it has kept the step (kind, key) that `at` picks."""

    class StoppingLog(RunLog):
        def put(self, kind: str, *key: Any, value: Any) -> Any:
            out = super().put(kind, *key, value=value)
            if at(kind, key):
                raise Stop
            return out

    return StoppingLog

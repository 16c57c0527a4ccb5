"""A benchmark's results kept as they come: one JSON line per step that has happened (a warm-up batch planned, a
scenario made, a task submitted, a task finished (its plan left out: the reports need its outcome and metrics,
and the service keeps the plan), a cache copied), flushed as it is written. A run stopped at any
point continues where it stopped (`--resume`): what the log holds is read back instead of asked again, a task it
saw submitted is waited for (the service keeps its jobs across a restart), and every other step runs as it would
have, so a resumed run ends with the results an uninterrupted one has. A report can be made from a partial log."""

from __future__ import annotations

import json
import os
import threading
import time
from pathlib import Path
from typing import Any

from clients.sdk import ClientError, MeCoClient
from service.public import TaskPublic

RUN_DIR = "run"  # under a bench's --out: the log and its services' data dirs (kept out of git: .gitignore)
LOG_NAME = "results.jsonl"
POLL_S = 0.05  # how often a submitted task is read until it ends (a hit takes a few hundredths of a second)


class RunLogError(ClientError, ValueError):
    """The log cannot be used as asked: it holds another run, or a run was started over a log without --resume."""


class RunLog:
    """Steps by kind and key; `path` None keeps them in memory only (a run without --out)."""

    def __init__(self, path: Path | None = None, params: dict[str, Any] | None = None, resume: bool = False,
                 prefix: tuple[Any, ...] = ()) -> None:
        self.path, self.prefix = path, prefix
        self._steps: dict[str, Any] = {}
        self._lock = threading.Lock()
        self._params = params or {}
        if path is None:
            return
        held, whole = read_lines(path) if path.exists() else ([], True)
        if held and not resume:
            raise RunLogError(f"{path} holds a run already: --resume to continue it, or remove {path.parent} to "
                              "start over")
        if held and held[0].get("params") != self._params:
            raise RunLogError(f"{path} holds a run with other parameters ({held[0].get('params')}); it cannot be "
                              "resumed with these")
        fat = False
        for line in held[1:]:
            if line.get("dropped"):
                self._steps.pop(line["key"], None)
                continue
            if line["key"].startswith('["done"') and line["value"].pop("plan", None) is not None:
                fat = True  # a log written before finished tasks left their plans out: made small once
            self._steps[line["key"]] = line["value"]
        if not whole or fat:  # drop the line a stop cut short, so that what follows it is read next time
            path.write_text("".join(json.dumps(line) + "\n" for line in held), encoding="utf-8")
        if not held:
            path.parent.mkdir(parents=True, exist_ok=True)
            self._append({"params": self._params})

    def scope(self, *prefix: Any) -> RunLog:
        """The same log with every key of the view below `prefix` (one planner's run within a paper run)."""
        view = type(self).__new__(type(self))
        view.__dict__.update(self.__dict__)
        view.prefix = (*self.prefix, *prefix)
        return view

    def _key(self, kind: str, key: tuple[Any, ...]) -> str:
        return json.dumps([kind, *self.prefix, *key])

    def get(self, kind: str, *key: Any) -> Any:
        return self._steps.get(self._key(kind, key))

    def put(self, kind: str, *key: Any, value: Any) -> Any:
        k = self._key(kind, key)
        with self._lock:
            self._steps[k] = value
            if self.path is not None:
                self._append({"key": k, "value": value, "t": round(time.time(), 2)})  # t: where a run's time goes
        return value

    def drop(self, kind: str, *key: Any) -> None:
        """Forget a step, so that it runs again (clients/carry.py: what ran on a store this machine does not have)."""
        k = self._key(kind, key)
        with self._lock:
            if self._steps.pop(k, None) is not None and self.path is not None:
                self._append({"key": k, "dropped": True, "t": round(time.time(), 2)})

    def _append(self, line: dict[str, Any]) -> None:
        with self.path.open("a", encoding="utf-8") as f:  # type: ignore[union-attr]
            f.write(json.dumps(line) + "\n")
            f.flush()
            os.fsync(f.fileno())

    def items(self, kind: str) -> list[tuple[list[Any], Any]]:
        """Every (key below the prefix, value) of `kind` in the log, in the order they were written."""
        n = len(self.prefix)
        return [(key[1 + n:], v) for k, v in self._steps.items()
                if (key := json.loads(k))[0] == kind and key[1:1 + n] == list(self.prefix)]

    def task(self, client: MeCoClient, key: tuple[Any, ...], spec: dict[str, Any], **options: Any) -> TaskPublic:
        """The task under `key` as it finished: from the log, or waited for if the log saw it submitted, or
        submitted now (its id written before it is waited for, so that a stop in between loses nothing)."""
        if (done := self.get("done", *key)) is not None:
            return TaskPublic.model_validate(done)
        if (task_id := self.get("submitted", *key)) is None:
            task_id = self.put("submitted", *key, value=client.submit(spec, **options).id)
        task = client.wait(task_id, poll_s=POLL_S)
        self.put("done", *key, value=task.model_dump(mode="json", exclude={"plan"}))
        return task


def read_lines(path: Path) -> tuple[list[dict[str, Any]], bool]:
    """The log's lines up to the first a stop in mid-write cut short, and whether there was none."""
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            return out, False
    return out, True

"""The Python SDK: a small typed client of the planning service over httpx. Responses are parsed into the
models the service declares (service/public.py); every 4xx and 5xx becomes an APIError carrying the server's
message."""

from __future__ import annotations

import time
from typing import Any

import httpx

from service.public import (
    CacheExport,
    CacheStats,
    EntriesPublic,
    EntryDetail,
    EntryPublic,
    ImportPublic,
    JobAccepted,
    RevalidationPublic,
    ScenarioPublic,
    TaskPublic,
    TaskSpecPublic,
    TrajectoriesPublic,
    ValidationPublic,
)

FINISHED = ("succeeded", "failed")


class ClientError(Exception):
    """Root of the SDK's and the clients' errors: the service refused or failed a call (APIError), or a wait
    ran out (Timeout)."""


class APIError(ClientError):
    """The service refused a call (4xx) or failed (5xx); `detail` is its message, `errors` the field errors."""

    def __init__(self, status: int, detail: str, errors: list[dict[str, Any]] | None = None) -> None:
        super().__init__(f"HTTP {status}: {detail}")
        self.status, self.detail, self.errors = status, detail, errors or []


class AuthError(APIError):
    """401 (no or unknown key) or 403 (the key's role may not make this call)."""


class NotFound(APIError):
    pass


class InvalidRequest(APIError):
    """422: `errors` lists each failed check with its field (`loc`) and message (`msg`)."""


class ServerError(APIError):
    pass


class Timeout(ClientError):
    """A task did not finish within the time the caller gave it."""


def _poll(read: Any, what: str, timeout_s: float, poll_s: float) -> Any:
    deadline = time.monotonic() + timeout_s
    while True:
        out = read()
        if out.status in FINISHED:
            return out
        if time.monotonic() > deadline:
            raise Timeout(f"{what} is still {out.status} after {timeout_s} s")
        time.sleep(poll_s)


def scenario_task(made: ScenarioPublic) -> TaskSpecPublic:
    """The task a scenario job made (raises if it made none)."""
    if made.task is None:
        raise ServerError(500, f"scenario {made.id} failed: {made.error.message if made.error else made.status}")
    return made.task


def _raise_for(r: httpx.Response) -> None:
    if r.status_code < 400:
        return
    try:
        body = r.json()
    except ValueError:
        body = {"detail": r.text[:500] or r.reason_phrase}
    detail = body.get("detail") if isinstance(body, dict) else body
    errors = detail if isinstance(detail, list) else None
    if errors:
        detail = "; ".join(f"{'.'.join(str(x) for x in e.get('loc', []))}: {e.get('msg')}" for e in errors)
    cls = {401: AuthError, 403: AuthError, 404: NotFound, 422: InvalidRequest}.get(
        r.status_code, ServerError if r.status_code >= 500 else APIError)
    raise cls(r.status_code, str(detail), errors)


class MeCoClient:
    """MeCoClient(url, key): submit tasks, read them back, make scenario tasks, read the cache's stats."""

    def __init__(self, url: str, key: str, timeout_s: float = 120.0, transport: httpx.BaseTransport | None = None):
        self.url = url.rstrip("/")
        self._http = httpx.Client(base_url=self.url, timeout=timeout_s, transport=transport,
                                  headers={"Authorization": f"Bearer {key}"})

    def __enter__(self) -> MeCoClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._http.close()

    def _call(self, method: str, path: str, **kw: Any) -> httpx.Response:
        r = self._http.request(method, path, **kw)
        _raise_for(r)
        return r

    def submit(self, spec: dict[str, Any], wait: float | None = None, **options: Any) -> TaskPublic | JobAccepted:
        """POST a TaskSpec (plus options such as memoize, planner); with `wait` the finished task if it was
        done within that many seconds (at most 60 per call), else {id, status}."""
        params = {"wait": wait} if wait else None
        r = self._call("POST", "/v1/tasks", params=params, json={**spec, **options})
        return (TaskPublic.model_validate_json(r.content) if r.status_code == 200
                else JobAccepted.model_validate_json(r.content))

    def get(self, task_id: str) -> TaskPublic:
        return TaskPublic.model_validate_json(self._call("GET", f"/v1/tasks/{task_id}").content)

    def trajectories(self, task_id: str, format: str = "joint_trajectory", partial: bool = False
                     ) -> TrajectoriesPublic:
        """A succeeded task's plan per robot and step as trajectory_msgs/JointTrajectory, with the joint names of
        each robot's own controller and grasp times; `partial`: a failed task's steps that ran before it failed."""
        r = self._call("GET", f"/v1/tasks/{task_id}/trajectories", params={"format": format, "partial": partial})
        return TrajectoriesPublic.model_validate(r.json())

    def wait(self, task_id: str, timeout_s: float = 900.0, poll_s: float = 0.5) -> TaskPublic:
        """Poll until the task has succeeded or failed."""
        return _poll(lambda: self.get(task_id), f"task {task_id}", timeout_s, poll_s)

    def run(self, spec: dict[str, Any], timeout_s: float = 900.0, **options: Any) -> TaskPublic:
        """Submit and wait for the finished task."""
        first = self.submit(spec, wait=min(60.0, timeout_s), **options)
        return first if isinstance(first, TaskPublic) else self.wait(first.id, timeout_s)

    def _finished(self, path: str, body: dict[str, Any], read: Any, timeout_s: float) -> Any:
        """POST a job with ?wait, then poll `read(id)` until it has ended."""
        r = self._call("POST", path, params={"wait": min(60.0, timeout_s)}, json=body)
        if r.status_code == 200:
            return r.json()
        job_id = r.json()["id"]
        return _poll(lambda: read(job_id), f"job {job_id}", timeout_s, 0.5).model_dump(mode="json")

    def scenario(self, family: str, mode: str, seed: int = 0, timeout_s: float = 900.0,
                 sampler: str = "mecobench") -> dict[str, Any]:
        """A MeCoBench task (random, similar, dissimilar, near) made against the live cache, ready to submit;
        `sampler` rocobench draws RoCoBench's own layout instead."""
        return scenario_task(self.make_scenario(family, mode, seed, timeout_s, sampler)).model_dump()

    def make_scenario(self, family: str, mode: str, seed: int = 0, timeout_s: float = 900.0,
                      sampler: str = "mecobench") -> ScenarioPublic:
        """The scenario job as made: its task and what similarity testing said of it (raises if none was made)."""
        body = {"family": family, "mode": mode, "seed": seed, "sampler": sampler}
        out = ScenarioPublic.model_validate(self._finished("/v1/scenarios", body, self.scenario_job, timeout_s))
        scenario_task(out)
        return out

    def scenario_job(self, scenario_id: str) -> ScenarioPublic:
        return ScenarioPublic.model_validate(self._call("GET", f"/v1/scenarios/{scenario_id}").json())

    def validate(self, scene: dict[str, Any], plan: dict[str, Any] | None = None, task_id: str | None = None,
                 timeout_s: float = 900.0) -> ValidationPublic:
        """Check a plan (as `get` returns it: `task.plan.model_dump()`) or a finished task's plan on a scene
        (`family` and `scene_seed` or `objects`) exactly as it is."""
        body = {**scene, **({"plan": plan} if plan is not None else {}), **({"task_id": task_id} if task_id else {})}
        return ValidationPublic.model_validate(self._finished("/v1/plans/validate", body, self.validation, timeout_s))

    def validation(self, validation_id: str) -> ValidationPublic:
        return ValidationPublic.model_validate(self._call("GET", f"/v1/plans/validations/{validation_id}").json())

    def info(self) -> dict[str, Any]:
        """The service's LLM backend, database, queue and k per family (what a report names)."""
        return self._call("GET", "/v1/info").json()

    def stats(self) -> CacheStats:
        return CacheStats.model_validate(self._call("GET", "/v1/cache/stats").json())

    def entries(self, family: str | None = None, limit: int = 50, offset: int = 0) -> EntriesPublic:
        params = {"limit": limit, "offset": offset, **({"family": family} if family else {})}
        return EntriesPublic.model_validate(self._call("GET", "/v1/cache/entries", params=params).json())

    def entry(self, entry_id: str) -> EntryDetail:
        return EntryDetail.model_validate(self._call("GET", f"/v1/cache/entries/{entry_id}").json())

    def pin(self, entry_id: str) -> EntryPublic:
        """Keep the entry in its cache table whatever its frequency (admin)."""
        return EntryPublic.model_validate(self._call("POST", f"/v1/cache/entries/{entry_id}/pin").json())

    def unpin(self, entry_id: str) -> EntryPublic:
        return EntryPublic.model_validate(self._call("POST", f"/v1/cache/entries/{entry_id}/unpin").json())

    def export_cache(self, family: str) -> CacheExport:
        """The family's entries in the exchange format (admin), for `import_cache` on another service."""
        return CacheExport.model_validate(self._call("GET", "/v1/cache/export", params={"family": family}).json())

    def import_cache(self, document: CacheExport, wait_s: float = 0.0) -> str:
        """Start an import (admin): its job id, for `import_job`; each entry is re-validated before it is added."""
        r = self._call("POST", "/v1/cache/import", params={"wait": wait_s}, json=document.model_dump(mode="json"))
        return r.json()["id"]

    def import_job(self, job_id: str) -> ImportPublic:
        """An import's progress (`checked` of `entries`) and, once done, what it added and refused."""
        return ImportPublic.model_validate(self._call("GET", f"/v1/cache/imports/{job_id}").json())

    def wait_import(self, job_id: str, timeout_s: float = 900.0, poll_s: float = 0.5) -> ImportPublic:
        """Poll until the import has succeeded or failed."""
        return _poll(lambda: self.import_job(job_id), f"import {job_id}", timeout_s, poll_s)

    def revalidate(self, family: str) -> str:
        """Start re-validating the family's stale entries (admin): its job id, for `revalidation`."""
        return self._call("POST", "/v1/cache/revalidate", params={"family": family}).json()["id"]

    def revalidation(self, job_id: str) -> RevalidationPublic:
        return RevalidationPublic.model_validate(self._call("GET", f"/v1/cache/revalidations/{job_id}").json())

    def delete_entry(self, entry_id: str) -> None:
        self._call("DELETE", f"/v1/cache/entries/{entry_id}")

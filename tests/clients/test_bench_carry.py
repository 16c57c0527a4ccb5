"""What a run carried to another machine with its log only forgets, so that it runs again, and keeps
(clients/carry.py); tests/clients/test_bench_resume.py carries a whole run."""

from __future__ import annotations

from clients.carry import FORGOTTEN, forget_lost
from clients.runlog import RunLog


def test_what_a_carried_log_forgets_and_keeps() -> None:
    log = RunLog()
    log.put("warm-batch", "", "sort_cubes", 0, value=[10000, 10002])
    for s in (10000, 10001):
        log.put("done", "warm", "", "sort_cubes", s, value={"status": "succeeded"})
    log.put("warmed", "", "sort_cubes", value={"tried": 2})
    log.put("scenario", "sort_cubes", "random", 0, value={"made": {}})
    log.put("done", "warm", "no-selective", "sort_cubes", 10000, value={})  # an own-cache arm's warm-up
    log.put("warmed", "no-selective", "sort_cubes", value={"tried": 1})
    for method in ("plain", "meco", "no-splanner", "no-selective"):
        log.put("done", "task", "sort_cubes", "random", 0, method, value={})
    log.put("submitted", "task", "sort_cubes", "random", 1, "plain", value="gone")  # on the lost warm service
    log.put("after", "meco", "sort_cubes", value=3)  # meco finished; no-splanner and no-selective did not
    said = forget_lost(log, True, True, ["meco", "no-splanner", "no-selective"], ["sort_cubes"])
    assert log.get("warmed", "", "sort_cubes") is None and log.get(FORGOTTEN, "", "sort_cubes") == {"tried": 2}
    assert log.get("warm-batch", "", "sort_cubes", 0) is None and not log.items("submitted")
    assert log.get("scenario", "sort_cubes", "random", 0) == {"made": {}}  # made on an equal store: kept
    kept = {k[-1] for k, _ in log.items("done") if k[0] == "task"}
    assert kept == {"plain", "meco"}  # plain's finished task and the finished arm's stay
    assert not [k for k, _ in log.items("done") if k[0] == "warm"]
    assert log.get(FORGOTTEN, "no-selective", "sort_cubes") == {"tried": 1}
    assert log.get("after", "meco", "sort_cubes") == 3
    assert "no-splanner: runs again from its start" in said and "no-selective: runs again from its start" in said

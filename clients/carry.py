"""A run carried to another machine with its log only (clients/runlog.py), without its services' stores: what
ran on a store this machine does not have is forgotten, so that it runs again, and what does not depend on a
store is kept. A finished arm's results stay (they are all in the log); an unfinished arm on a lost store runs
again from its start, on a copy of the warm cache (it cannot go on from the middle: the tasks before admitted
to a cache that is gone); plain's finished tasks stay (plain neither reads nor writes a cache); a lost warm
store is filled again, and the fill must come out as the lost one did (warm_up checks it against what the log
said), else the arms that finished and those that run now would not have met the same cache."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from clients.runlog import RunLog

FORGOTTEN = "forgotten-warmed"  # the log kind that keeps a forgotten fill's summary, for warm_up to check


def arm_finished(log: RunLog, method: str, families: Iterable[str]) -> bool:
    """Every task of the deployed arm `method` has run: it logs its cache's size after its last task."""
    return all(log.get("after", method, family) is not None for family in families)


def forget_lost(log: RunLog, warm_lost: bool, refill: bool, lost_arms: Iterable[str],
                families: list[str]) -> list[str]:
    """Forget, in one planner's `log`, the steps that ran on lost stores: the warm store's warm-up if it is to
    be filled again (`refill`; not when it starts from a copy of an equal one), an own-cache arm's with the arm,
    every task of an unfinished arm of `lost_arms`, and every task submitted to a lost service and never seen
    done (plain's on the warm store, if `warm_lost`). Returns what it forgot, one line each."""
    lost = {m for m in lost_arms if not arm_finished(log, m, families)}
    gone = ({""} if refill else set()) | lost  # whose warm-up ran on a lost store ("": the warm store's own)
    said = []
    for (arm, family), value in log.items("warmed"):
        if arm in gone:
            log.put(FORGOTTEN, arm, family, value=value)
            log.drop("warmed", arm, family)
            said.append(f"{family} {arm or 'warm'}: filled again")
    for arm, family, n in [k for k, _ in log.items("warm-batch") if k[0] in gone]:
        log.drop("warm-batch", arm, family, n)
    for kind in ("done", "submitted"):
        for key in [k for k, _ in log.items(kind) if _lost_task(log, k, gone, lost, warm_lost)]:
            log.drop(kind, *key)
    for kind in ("copied", "after"):
        for method, family in [k for k, _ in log.items(kind) if k[0] in lost]:
            log.drop(kind, method, family)
    said += [f"{m}: runs again from its start" for m in sorted(lost)]
    return said


def _lost_task(log: RunLog, key: list[Any], gone: set[str], lost: set[str], warm_lost: bool) -> bool:
    if key[0] == "warm":  # ("warm", arm, family, seed)
        return key[1] in gone
    method = key[-1]  # ("task", family, mode, i, method)
    pending = log.get("done", *key) is None
    return method in lost or (method == "plain" and warm_lost and pending)


def same_fill(forgotten: dict[str, Any], refilled: dict[str, Any]) -> bool:
    """A fill made again is the lost one: the same seeds tried, the same entries held, the same refusals."""
    keys = ("wanted", "tried", "global_table", "cache_entries", "refused")
    return all(forgotten.get(k) == refilled.get(k) for k in keys)

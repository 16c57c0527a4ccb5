"""Solve a task of each family given, then a similar one against the first's cache (the S-Planner's case), then
the first again with plain LLM planning against a stand-in that makes mistakes (rounds of failed attempts), in
this process, and print a JSON line per task: its source, the hash of its plan (trajectories included), LLM
calls and tokens. test_reproducible.py runs this in fresh processes and compares:
`python -m tests.worker.reproduce sort_cubes pack_grocery` (families in the order to solve them)."""

from __future__ import annotations

import hashlib
import json
import sys

from sim.families import load
from worker.engine.engine import Engine
from worker.engine.scenarios import scenario
from worker.engine.store import InMemoryStore
from worker.llm.client import ChatClient
from worker.standin.server import start_in_thread

SCENE_SEED = 4
TASK_SEED = 7


def plan_hash(plan_dict: dict) -> str:
    return hashlib.sha256(json.dumps(plan_dict, sort_keys=True).encode()).hexdigest()


def main(families: list[str]) -> None:
    url, stop = start_in_thread(seed=0, quiet=True, error_rate=0.0, fix_rate=1.0)
    wrong_url, stop_wrong = start_in_thread(seed=0, quiet=True)  # the families' calibrated mistakes
    try:
        engine = Engine(ChatClient(url, "meco-standin"), "central")
        wrong = Engine(ChatClient(wrong_url, "meco-standin"), "central", cells=engine.cells)
        for name in families:
            store = InMemoryStore()  # each family's tasks see only their own cache
            first = load(name).sample(SCENE_SEED)
            solved = [("first", engine.solve(store, first, seed=TASK_SEED))]
            similar = scenario(engine.cell(name), store, "near", SCENE_SEED).spec  # near the task just cached
            solved.append(("similar", engine.solve(store, similar, seed=TASK_SEED)))
            solved.append(("mistakes", wrong.solve(InMemoryStore(), first, memoize=False, seed=TASK_SEED)))
            for label, sol in solved:
                m = sol.metrics
                print(json.dumps({"family": name, "task": label, "source": sol.source, "success": sol.success,
                                  "plan": plan_hash(sol.plan.to_dict()), "llm_calls": m.llm_calls,
                                  "prompt_tokens": m.prompt_tokens, "completion_tokens": m.completion_tokens}),
                      flush=True)
    finally:
        stop()
        stop_wrong()


if __name__ == "__main__":
    main(sys.argv[1:])

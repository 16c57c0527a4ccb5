"""The paper's ablations (section 5.3, Table 1, and the appendix) as switches of one solve: what MeCo does
without one of its mechanisms, so that a benchmark measures what each one is worth.

- `no-similarity`: no similarity testing; the reference is the cache-table task with the smallest average
  positional change of objects (the paper's choice), whatever its alpha or Pi.
- `no-splanner`: the reference's plan is replayed as it is (worker/engine/replay.py); where a step fails, the
  LLM continues from there (the paper: "directly reuses the previous trajectory").
- `no-continuous`: after an S-Planner failure, the LLM plans again from the initial scene.
- `no-selective`: every successful task is admitted (no S <= S_base test, no de-duplication), LFU's top k as
  ever (appendix A.2).

Our own variants, under names of their own (not the paper's, never reported as its rows):
- `no-splanner-example`: a hit goes to the LLM, with the reference's plan shown as an example.
- `no-selective-fifo`: every success admitted, the oldest entries leaving first once the family holds k."""

from __future__ import annotations

from sim.runner import Cell
from sim.task import TaskSpec
from worker.engine.ranking import Ranking, Tested
from worker.engine.similarity import Match, Similarity, displacement, same_context
from worker.engine.store import CacheStore, DecodedTasks

NO_SPLANNER = ("no-splanner", "no-splanner-example")  # no S-Planner, and so no identical shortcut either


def nearest_reference(store: CacheStore, decoded: DecodedTasks, cell: Cell, spec: TaskSpec) -> Ranking:
    """The ablation without similarity testing: the cache-table task of the same context (objects, C,
    obstacles) whose objects moved least on average, taken as similar untested; no next reference."""
    family = cell.family
    scenes = store.specs(store.cache_ids(family.name))  # the scenes only: the one chosen is decoded, not all k
    near = [(displacement(s, spec), i) for i, s in scenes.items() if same_context(family, s, spec) is None]
    out = Ranking(pool=[])
    best = next((t for _, i in sorted(near) if (t := decoded.get(store, i)) is not None), None)
    if best is None:
        return out
    d = displacement(best.spec, spec)
    why = f"no similarity testing (ablation): the nearest cache-table task, objects moved {d:.3f} m on average"
    out.matches.append(Match(best, Similarity(True, round(1.0 / (1.0 + d), 4), why)))
    out.tested.append(Tested(best.id, round(1.0 / (1.0 + d), 4), True, why))
    out.pool.append(best)
    return out

"""The MeCo engine: one task from spec to validated, executed plan. Search the family's cache table for a
similar task; on a hit, the S-Planner adapts its plan and, where a step breaks, the LLM continues from there
(continuous planning); on a miss, the LLM plans. Solved tasks then go through selective caching."""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

from sim.errors import ErrorCode
from sim.families import load
from sim.families.family import Family
from sim.names import ABLATIONS
from sim.plan import Plan
from sim.runner import Cell
from sim.state import SceneState
from sim.task import TaskSpec
from sim.twin import Snapshot
from worker.engine.ablations import NO_SPLANNER, nearest_reference
from worker.engine.caching import Admission, admit, admit_fifo, record_hit
from worker.engine.continuous import continue_plan, plan_task, planner_named
from worker.engine.plans import unreadable
from worker.engine.ranking import Ranking, rank
from worker.engine.replay import replay_plan
from worker.engine.search_record import Attempt, record, why_missed
from worker.engine.similarity import Match, displacement
from worker.engine.splanner import SPlannerRun, run_splanner
from worker.engine.store import CacheStore, DecodedTasks
from worker.engine.task_model import CachedTask, context_key, exact_key, signature
from worker.engine.traces import TraceCache
from worker.llm.client import BudgetedChat
from worker.llm.loop import LoopResult
from worker.llm.planner import Chat
from worker.llm.prompts import example_block


def _same_task(family: Family, a: TaskSpec, b: TaskSpec) -> bool:
    """The identical task: its plan was validated on exactly this scene (everything its reset depends on, scene
    parameters included), so it is served as it is, from the cache table or from further down the global table
    (where the hit then helps it rise by LFU)."""
    a, b = family.stated(a), family.stated(b)
    return ((a.family, a.objects, a.obstacles, a.constraints, a.params)
            == (b.family, b.objects, b.obstacles, b.constraints, b.params)
            and (a.start, a.scaling) == (b.start, b.scaling))


# Entries the global search after a miss reads at most: with 100,000 entries of one layout, loading and ordering
# every scene took 10 s of a worker after each miss, whatever its 2 s bound on the search itself.
GLOBAL_CANDIDATES = 2000


UNREACHABLE = {"ik", "reach"}  # Reason kinds of a goal no robot configuration reaches


def failure_code(loop: LoopResult | None) -> ErrorCode:
    """A failed task's code from why its last step failed: every reason a goal out of reach is NO_IK_SOLUTION."""
    if loop is not None and loop.last_kinds and set(loop.last_kinds) <= UNREACHABLE:
        return ErrorCode.NO_IK_SOLUTION
    return ErrorCode.PLANNING_FAILED


def not_complete(family: Family, state: SceneState, steps: int, loop: LoopResult | None) -> str:
    """A failed task's error: what the success rule finds wrong after the last step, object by object, and why
    the planner's last attempts were refused, so that a caller need not resubmit to learn it."""
    text = f"the task is not complete after the last step ({steps} executed): " + "; ".join(family.unmet(state))
    if loop is not None and loop.last_reasons:
        text += f". The last attempt after step {steps} was refused: {loop.last_reasons[-1]}"
    return text


def sampling_seed(seed: int, spec: TaskSpec) -> int:
    """The LLM's sampling seed for a task: its planning seed and its scene exactly (31 bits, as any backend
    takes). The same task asked again is the same draw; two tasks whose prompts read alike (a symbolic scene
    text hides the poses) are independent draws, as they would be of a real model."""
    digest = hashlib.sha256(f"{seed}\x00{exact_key(spec)}".encode()).digest()
    return int.from_bytes(digest[:4], "little") & 0x7FFFFFFF


def default_k(family: str) -> int:
    """The paper's k of the family (an operator overrides it through the settings)."""
    return load(family).memo.k


@dataclass
class Metrics:
    planning_time_s: float = 0.0  # everything but physics: search, S-Planner, LLM, IK and motion planning
    search_time_s: float = 0.0
    splanner_time_s: float = 0.0
    llm_time_s: float = 0.0  # the LLM's share, its modelled latency included
    modelled_llm_time_s: float = 0.0  # LLM latency the backend modelled rather than took (part of both above)
    motion_planning_time_s: float = 0.0
    sim_time_s: float = 0.0  # physics, and the validator's checks of the steps before their physics
    validation_time_s: float = 0.0  # those checks (part of sim_time_s): the run of the plan is its validation
    reused_phases: int = 0  # S-Planner: motions taken from the reference as they were
    replanned_phases: int = 0  # S-Planner: motions planned anew (moved goals, key points)
    llm_calls: int = 0
    prompt_tokens: int = 0
    completion_tokens: int = 0

    @property
    def tokens(self) -> int:
        return self.prompt_tokens + self.completion_tokens

    def add_llm(self, loop: LoopResult) -> None:
        """What an LLM planning loop spent."""
        self.llm_calls += loop.usage.calls
        self.prompt_tokens += loop.usage.prompt_tokens
        self.completion_tokens += loop.usage.completion_tokens
        self.llm_time_s += loop.usage.llm_time_s
        self.modelled_llm_time_s += loop.usage.modelled_s
        self.motion_planning_time_s += loop.motion_time_s
        self.sim_time_s += loop.sim_time_s + loop.check_time_s
        self.validation_time_s += loop.check_time_s


@dataclass
class Solution:
    success: bool
    source: str | None  # "identical", "s_planner", "s_planner+llm", "llm", "replay", "replay+llm" (the
    # no-splanner ablation); None: the scene was refused
    plan: Plan
    metrics: Metrics
    reference_task: str | None = None
    similarity: float | None = None
    error: str | None = None
    code: ErrorCode | None = None  # why it failed, as a client branches on it (None: it succeeded)
    admission: Admission | None = None
    splanner_failure: str | None = None
    settled: dict[str, float] = field(default_factory=dict)  # objects settling moved from their submitted poses
    missed: bool = False  # the cache table held nothing similar: the global table may be searched after the commit
    search: dict[str, Any] | None = None  # what the search tested and why (see search_record.record)

    def to_dict(self) -> dict[str, Any]:
        return {"success": self.success, "source": self.source, "plan": self.plan.to_dict(),
                "metrics": asdict(self.metrics), "reference_task": self.reference_task,
                "similarity": self.similarity, "error": self.error,
                "code": self.code.value if self.code else None, "settled": self.settled,
                "admitted": self.admission.admitted if self.admission else None, "search": self.search}


@dataclass
class Engine:
    """What a worker keeps between jobs: one loaded cell per family, the LLM client and the traces of cached
    reference paths. The cache it reads and writes is given to each solve (a job's store defers its writes to
    the job's commit)."""

    client: Chat
    planner: str = "central"
    k_of: Callable[[str], int] = default_k  # family -> its cache table's bound k
    llm_budget_s: float = 600.0  # LLM time one task may spend over all its calls [s]
    more_references: int = 2  # after an S-Planner failure, this many further similar references are tried
    global_search_s: float = 2.0  # wall-clock bound of the global-table search after a miss [s]
    cells: dict[str, Cell] = field(default_factory=dict)
    traces: TraceCache = field(default_factory=TraceCache)
    decoded: DecodedTasks = field(default_factory=DecodedTasks)
    keyed: set[tuple[str, str]] = field(default_factory=set)  # (store scope, family): all its entries have keys
    regions: dict[str, dict[str, str | None]] = field(default_factory=dict)  # cached task -> its objects' regions

    def cell(self, family: str) -> Cell:
        if family not in self.cells:
            self.cells[family] = Cell(load(family))
        return self.cells[family]

    def _keyed(self, store: CacheStore, family: Family) -> None:
        """Entries stored before the keys existed get them (computing a region needs the family), once per
        family and cache by each worker: every entry written since carries its keys."""
        if (store.scope, family.name) in self.keyed:
            return
        for task in store.keyless(family.name):
            store.set_keys(task.id, exact_key(task.spec), context_key(family, task.spec))
        self.keyed.add((store.scope, family.name))

    def fresh(self, store: CacheStore, cell: Cell, ids: list[str]) -> list[str]:
        """The entries validated in this cell's twin, in order; the others are stale (`meco cache revalidate`).
        A copy this worker decoded with this twin's stamp is fresh as it is (a revalidation only ever stamps an
        entry anew, its plan unchanged); the store is asked only of the others. An entry that states no
        fingerprint (made by code that gives none: the tests' references, the search bench's padding) is taken
        as this twin's; the engine and imports always state one."""
        mine = ("", cell.fingerprint)
        ask = {i for i in ids if (t := self.decoded.peek(i)) is None or t.fingerprint not in mine}
        if not ask:
            return ids
        stamps = store.fingerprints(sorted(ask))
        for i, stamp in stamps.items():
            if (t := self.decoded.peek(i)) is not None:
                t.fingerprint = stamp  # revalidated since it was decoded: no need to ask again
        return [i for i in ids if i not in ask or stamps.get(i) in mine]

    def identical(self, store: CacheStore, cell: Cell, spec: TaskSpec) -> CachedTask | None:
        """The identical task anywhere in the global table, looked up by its exact key, validated in this twin
        (an entry of another twin is stale until validated again); its plan decoded once per worker (a
        repeated task is served without reading its plan again)."""
        family = cell.family
        self._keyed(store, family)
        ids = self.fresh(store, cell, store.exact_ids(family.name, exact_key(spec)))
        scenes = store.specs(ids) if ids else {}
        same = next((i for i in ids if i in scenes and _same_task(family, scenes[i], spec)), None)
        return None if same is None else self.decoded.get(store, same)

    def rank_cache(self, store: CacheStore, cell: Cell, spec: TaskSpec) -> Ranking:
        """The cache table's candidates, looked up by the task's context key, ranked by similarity (the cell
        holds `spec`); a miss explains itself."""
        family = cell.family
        self._keyed(store, family)
        table = store.cache_ids(family.name)
        # Only the cache table's entries are asked for (by primary key): however many entries of the global
        # table share the task's layout (thousands do, in a fleet's cache), the lookup costs k.
        ids = set(self.fresh(store, cell, store.context_ids(family.name, context_key(family, spec), table)))
        tasks = [t for t in (self.decoded.get(store, i) for i in sorted(ids)) if t is not None]
        ranking = rank(cell, tasks, spec, 1, self.traces)
        if not ranking.matches and not ranking.tested:  # the scenes only: decoding the table's plans to say why
            held = store.specs(table)  # took 10 s of a Make Sandwich miss (k 700, more than `decoded` keeps)
            scenes = {i: held[i] for i in table if i in held}
            ranking.tested += why_missed(family, scenes, spec, ranking, self.regions)
        return ranking

    def solve(self, store: CacheStore, spec: TaskSpec, memoize: bool = True, planner: str | None = None,
              seed: int = 0, search_cache: bool = True, admit_result: bool = True,
              ablation: str | None = None, deadline: float | None = None) -> Solution:
        """Plan and execute one task. memoize=False is plain LLM planning; search_cache=False plans with the
        LLM but still offers the result to the cache (how a cache is warmed); admit_result=False uses the cache
        but changes nothing in it, neither an entry nor a frequency (how a benchmark keeps its warm cache as
        it was); `ablation` (one of ABLATIONS) leaves one MeCo mechanism out (worker/engine/ablations.py).
        `deadline` (epoch [s]): past it, planning raises TimedOut wherever it is (the caller commits nothing)."""
        if ablation is not None and ablation not in ABLATIONS:
            raise ValueError(f"unknown ablation {ablation!r}; valid: {', '.join(ABLATIONS)}")
        cell = self.cell(spec.family)
        cell.twin.deadline = deadline
        try:
            cell.twin.on_time()
            return self._solve(cell, store, spec, memoize, planner, seed, search_cache, admit_result, ablation)
        finally:
            cell.twin.deadline = None

    def _solve(self, cell: Cell, store: CacheStore, spec: TaskSpec, memoize: bool, planner: str | None,  # noqa: C901
               seed: int, search_cache: bool, admit_result: bool, ablation: str | None) -> Solution:
        """One request's whole data flow, in order (see solve)."""
        t0 = time.perf_counter()
        family = cell.family
        spec = family.stated(spec)
        k = self.k_of(family.name)
        m = Metrics()
        searching = memoize and search_cache
        if searching and ablation not in NO_SPLANNER:  # an identical task's plan is served by the S-Planner's path
            same = self.identical(store, cell, spec)
            m.search_time_s = time.perf_counter() - t0
            if same is not None:  # served before the twin is even reset
                if admit_result:
                    record_hit(store, same, k)
                m.search_time_s = m.planning_time_s = time.perf_counter() - t0
                return Solution(True, "identical", same.plan, m, same.id, 1.0,
                                admission=Admission(False, "identical to a cached task"),
                                search={"summary": f"identical to cached task {same.id}", "near_miss": False,
                                        "tested": 1, "skipped": 0, "candidates": [], "used": same.id,
                                        "attempts": []})
        settling = cell.reset(spec)
        if settling.refusal is not None:
            m.planning_time_s = time.perf_counter() - t0
            return Solution(False, None, Plan(), m, error=settling.refusal, code=settling.code)
        llm_planner = planner_named(planner or self.planner)
        client = BudgetedChat(self.client, self.llm_budget_s, sampling_seed(seed, spec))
        ranking = Ranking()
        if searching:
            ts = time.perf_counter()
            ranking = (nearest_reference(store, self.decoded, cell, spec) if ablation == "no-similarity"
                       else self.rank_cache(store, cell, spec))
            m.search_time_s += time.perf_counter() - ts
        match: Match | None = None
        attempts: list[Attempt] = []
        failure = None
        loop: LoopResult | None = None  # the LLM's planning, if it had a part
        credited: CachedTask | None = None  # the reference that carried (part of) the plan, if it succeeds
        if ranking.matches and ablation == "no-splanner":  # the paper's: the reference's plan as it is
            match = ranking.matches[0]  # the best
            credited = match.task
            run = replay_plan(cell, match.task)
            m.sim_time_s += run.sim_s + run.check_s
            m.validation_time_s += run.check_s
            steps, failure, source = list(run.steps), run.failure, "replay"
            if not family.success(cell.twin.state()):
                source = "replay+llm"
                loop = continue_plan(cell, llm_planner, client, seed, steps, failure)
                steps += loop.steps
                m.add_llm(loop)
        elif ranking.matches and ablation == "no-splanner-example":  # ours: the LLM plans, shown the reference
            match = ranking.matches[0]  # the best
            credited = match.task
            source = "llm"
            loop = plan_task(cell, llm_planner, client, seed, example=example_block(match.task.plan.steps))
            steps = list(loop.steps)
            m.add_llm(loop)
        elif ranking.matches:
            start = cell.twin.snapshot() if ablation == "no-continuous" else None
            match, run, attempts = self._adapt(cell, spec, ranking, seed, m)
            credited = match.task
            steps = list(run.steps)
            failure = run.failure
            source = "s_planner"
            if not family.success(cell.twin.state()) and start is not None:
                cell.twin.restore(start)  # the S-Planner's steps are thrown away: the LLM starts over
                source, credited = "llm", None
                loop = plan_task(cell, llm_planner, client, seed)
                steps = list(loop.steps)
                m.add_llm(loop)
            elif not family.success(cell.twin.state()):
                source = "s_planner+llm"
                loop = continue_plan(cell, llm_planner, client, seed, steps, failure)
                steps += loop.steps
                m.add_llm(loop)
        else:
            source = "llm"
            loop = plan_task(cell, llm_planner, client, seed)
            steps = list(loop.steps)
            m.add_llm(loop)
        success = family.success(cell.twin.state())
        plan = Plan(steps)
        error = None if success else not_complete(family, cell.twin.state(), len(steps), loop)
        code = None if success else failure_code(loop)
        # Every step ran through the validator's checks and physics as it is served (Cell.run_step), one run
        # from the initial scene: that run is the plan's validation. What is served must read back as it.
        misread = unreadable(family, plan) if success else None
        if misread is not None:
            success, error, code = (False, f"the plan does not read back as served: {misread.text()}",
                                    ErrorCode.INVALID_MOTION_PLAN)
        m.planning_time_s = time.perf_counter() - t0 - m.sim_time_s + m.modelled_llm_time_s
        if credited is not None and success and admit_result:  # only a reuse that served a valid plan counts
            record_hit(store, credited, k)
        admission = None
        if memoize and admit_result:
            solved = CachedTask.solved(family, spec, plan, cell.fingerprint)
            admission = (admit_fifo(store, solved, k, success) if ablation == "no-selective-fifo"
                         else admit(store, solved, None if ablation == "no-selective" else family.s_base(spec), k,
                                    success))
        return Solution(success, source, plan, m, match.task.id if match else None,
                        round(match.similarity.score, 4) if match else None, error, code, admission, failure,
                        settled=settling.moved, missed=searching and match is None,
                        search=record(family, ranking, attempts, match) if searching else None)

    def _adapt(self, cell: Cell, spec: TaskSpec, ranking: Ranking, seed: int,
               m: Metrics) -> tuple[Match, SPlannerRun, list[Attempt]]:
        """The S-Planner on the best similar reference; where it cannot carry the task, on the next best (up to
        `more_references` more, each found only when needed); if none does, the twin is left where the attempt
        that got furthest stopped, for continuous planning to go on from."""
        start = cell.twin.snapshot()
        best: tuple[int, Match, SPlannerRun, Snapshot] | None = None
        attempts: list[Attempt] = []
        match = ranking.best
        while match is not None:
            run = run_splanner(cell, match.task, seed)
            m.splanner_time_s += run.time_s - run.sim_s - run.check_s
            m.motion_planning_time_s += run.motion_s
            m.sim_time_s += run.sim_s + run.check_s
            m.validation_time_s += run.check_s
            if cell.family.success(cell.twin.state()):
                m.reused_phases, m.replanned_phases = run.reused_phases, run.planned_phases
                attempts.append(Attempt(match.task.id, "carried the task"))
                return match, run, attempts
            attempts.append(Attempt(match.task.id, _shortfall(run)))
            if best is None or len(run.steps) > best[0]:
                best = (len(run.steps), match, run, cell.twin.snapshot())
            if len(attempts) > self.more_references:
                break
            cell.twin.restore(start)
            ts = time.perf_counter()
            tried = {a.task_id for a in attempts}
            later = rank(cell, [t for t in ranking.pool if t.id not in tried], spec, 1, self.traces)
            ranking.merge(later)
            m.search_time_s += time.perf_counter() - ts
            match = later.best
        assert best is not None
        _, match, run, end = best
        cell.twin.restore(end)
        m.reused_phases, m.replanned_phases = run.reused_phases, run.planned_phases
        return match, run, attempts

    def credit_global(self, store: CacheStore, spec: TaskSpec, own: set[str]) -> str | None:
        """After a cache-table miss is answered: a similar task further down the global table gets the hit
        counted, so that tasks that keep being useful rise into the cache table (paper: the asynchronous global
        search). Candidates are looked up by context key, at most GLOBAL_CANDIDATES of them (those on the task's
        canonical grid cell first), and tried nearest first, for at most `global_search_s`; `own` are the entries
        the task itself added, never credited. The twin is reset to `spec`."""
        cell = self.cell(spec.family)
        family = cell.family
        skip = set(store.cache_ids(family.name)) | own
        ids = [i for i in store.nearest_ids(family.name, context_key(family, spec), signature(family, spec),
                                            GLOBAL_CANDIDATES + len(skip)) if i not in skip][:GLOBAL_CANDIDATES]
        if not ids:
            return None
        specs = store.specs(self.fresh(store, cell, ids))
        order = sorted(specs, key=lambda i: (displacement(specs[i], spec), i))
        cell.reset(spec)
        deadline = time.perf_counter() + self.global_search_s
        best: Match | None = None
        for task_id in order:
            if time.perf_counter() > deadline:
                break
            task = self.decoded.get(store, task_id)
            if task is None:
                continue
            found = rank(cell, [task], spec, 1, self.traces, floor=best.similarity.score if best else 0.0).best
            if found is not None:
                best = found
                if family.overlap == "low":
                    break  # nearest first: no later candidate maps with a higher score
        if best is None:
            return None
        record_hit(store, best.task, self.k_of(family.name))
        return best.task.id


def _shortfall(run: SPlannerRun) -> str:
    if run.failed_at is None:
        return f"ran out of reference steps after {len(run.steps)} without completing the task"
    return f"failed at reference step {run.failed_at + 1}: {run.failure}"

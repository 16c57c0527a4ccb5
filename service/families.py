"""The task families as the HTTP edge knows them: their facts read once from `python -m sim.families.manifest`
in a subprocess, so this process checks requests against the registered families (entry points included)
without loading MuJoCo, OMPL or the engine."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass
from functools import lru_cache

MANIFEST_TIMEOUT_S = 300


@dataclass(frozen=True)
class FamilyFacts:
    name: str
    overlap: str
    agents: list[str]
    objects: list[str]
    workspace: list[list[float]]  # lowest and highest corner a submitted object's origin may have [m]
    obstacle_names: list[str]
    constraint_options: list[str]
    scene_params: dict[str, dict[str, float | bool]]  # name -> lo, hi, default, integer (sim.families.family)
    k: int  # the paper's bound of the family's cache table
    controller_joints: dict[str, dict[str, str]]  # per robot: a plan's joint name -> its controller's name
    fingerprint: str  # of the workers' twin (sim/fingerprint.py): entries of another are stale
    knobs: dict[str, float | None]  # what a report names: tau, eps, eta, and the stand-in's error model


@lru_cache(maxsize=1)
def families() -> dict[str, FamilyFacts]:
    out = subprocess.run([sys.executable, "-m", "sim.families.manifest"], capture_output=True, text=True,
                         timeout=MANIFEST_TIMEOUT_S, check=False)
    if out.returncode != 0:
        raise RuntimeError(f"could not read the task families (python -m sim.families.manifest): {out.stderr[-2000:]}")
    return {name: FamilyFacts(**raw) for name, raw in json.loads(out.stdout).items()}

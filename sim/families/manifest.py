"""What the HTTP edge needs to know of every registered family to check a request and answer it (names, objects,
where they may stand, obstacles, constraints, scene parameters, the default k, each robot's controller joint
names, the MeCo parameters and the stand-in's error model a report names), as JSON:
`python -m sim.families.manifest`. The service reads it from a subprocess, so it checks requests against the very
families its workers run without loading MuJoCo."""

from __future__ import annotations

import json
from dataclasses import asdict
from typing import Any

from sim.families import ALL, load
from sim.families.family import Family
from sim.fingerprint import fingerprint
from sim.robots import robot_model
from sim.twin import Twin


def facts(family: Family) -> dict[str, Any]:
    return {"name": family.name, "overlap": family.overlap, "agents": [a.name for a in family.agents],
            "objects": list(family.objects), "workspace": [list(p) for p in family.workspace],
            "obstacle_names": list(family.obstacle_names), "constraint_options": list(family.constraint_options),
            "scene_params": {p.name: {"lo": p.lo, "hi": p.hi, "default": p.default, "integer": p.integer}
                             for p in family.scene_params},
            "k": family.memo.k, "controller_joints": {a.name: _controller_joints(a.prefix, a.robot, a.rail)
                                                      for a in family.agents},
            "fingerprint": fingerprint(Twin(family)),
            "knobs": {"tau": family.memo.tau, "eps": family.memo.eps, "eta": family.memo.eta,
                      **{f"standin_{n}": v for n, v in asdict(family.standin.errors).items()}}}


def _controller_joints(prefix: str, robot: str, rail: bool) -> dict[str, str]:
    """Each of a robot's planned joints (as plans name them) by the name its own controller gives it."""
    model = robot_model(robot, rail)
    return {prefix + j: c for j, c in zip(model.joint_names, model.controller_joints, strict=True)}


def manifest() -> dict[str, dict[str, Any]]:
    return {name: facts(load(name)) for name in sorted(ALL)}


if __name__ == "__main__":
    print(json.dumps(manifest()))

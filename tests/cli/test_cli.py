"""The `meco` command line, run as a user would (subprocesses of the installed console script)."""

from __future__ import annotations

import json
import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

import png

from cli.main import main

MECO = shutil.which("meco") or str(Path(sys.executable).with_name("meco"))


def _meco(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([MECO, *args], capture_output=True, text=True, timeout=600, check=False)


def test_sim_check_json_reports_each_seed() -> None:
    run = _meco("sim", "check", "--family", "sort_cubes", "--seeds", "3-4", "--json", "--workers", "2")
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    assert out["family"] == "sort_cubes"
    assert [r["seed"] for r in out["results"]] == [3, 4]
    for r in out["results"]:
        assert set(r) == {"seed", "success", "steps", "time_s", "reason", "plan"}
        assert r["success"] is True and r["reason"] is None and r["steps"] >= 3
    assert out["success_rate"] == 1.0


def test_sim_check_rejects_an_unknown_family() -> None:
    run = _meco("sim", "check", "--family", "fold_laundry", "--seeds", "0")
    assert run.returncode == 2
    assert "fold_laundry" in run.stderr and "sort_cubes" in run.stderr


def test_sim_render_writes_a_png_of_the_scene(tmp_path: Path) -> None:
    before, after = tmp_path / "before.png", tmp_path / "after.png"
    assert _meco("sim", "render", "--family", "pack_grocery", "--seed", "4", "--out", str(before),
                 "--width", "320", "--height", "240").returncode == 0
    run = _meco("sim", "render", "--family", "pack_grocery", "--seed", "4", "--after", "--out", str(after),
                "--width", "320", "--height", "240")
    assert run.returncode == 0, run.stderr
    images = []
    for path in (before, after):
        w, h, rows, _ = png.Reader(filename=str(path)).asRGB8()
        pixels = [list(r) for r in rows]
        assert (w, h) == (320, 240)
        images.append(pixels)
    flat = [v for row in images[0] for v in row]
    assert max(flat) - min(flat) > 100  # a scene, not a blank frame
    changed = sum(a != b for ra, rb in zip(images[0], images[1], strict=True) for a, b in zip(ra, rb, strict=True))
    assert changed > 0.01 * len(flat)  # the groceries moved into the bin


def _task_json(tmp_path: Path, family: str, seed: int) -> tuple[Path, dict]:
    """A task as GET /v1/tasks/{id} returns it: the scene and the expert's plan in the API's shape."""

    from service.crud import plan_public
    from sim.families import load
    from sim.runner import Cell

    cell = Cell(load(family))
    spec = cell.family.sample(seed)
    outcome = cell.run_expert(spec, seed)
    assert outcome.success
    task = {"family": family, "spec": spec.to_dict(),
            "plan": plan_public(outcome.plan.to_dict()["steps"]).model_dump(mode="json")}
    path = tmp_path / "task.json"
    path.write_text(json.dumps(task))
    return path, task


def test_sim_validate_accepts_a_plan_on_its_scene_and_names_what_breaks_on_another(tmp_path: Path) -> None:
    path, task = _task_json(tmp_path, "pack_grocery", 0)
    run = _meco("sim", "validate", str(path))
    assert run.returncode == 0, run.stdout + run.stderr
    assert run.stdout.strip().endswith("the task succeeds")
    # The same plan where the apple stands 5 cm further along x: Bob's grasp in step 1 closes beside it.
    scene = task["spec"]
    scene["objects"]["apple"]["position"][0] += 0.05
    moved = tmp_path / "scene.json"
    moved.write_text(json.dumps(scene))
    run = _meco("sim", "validate", str(path), "--scene", str(moved), "--json")
    assert run.returncode == 1
    out = json.loads(run.stdout)
    assert out["valid"] is False and out["success"] is False
    first = out["reasons"][0]
    assert (first["step"], first["kind"], first["robot"], first["object"]) == (1, "grasp", "Bob", "apple")
    run = _meco("sim", "validate", str(path), "--scene", str(moved))
    assert run.returncode == 1 and "step 1 (grasp, Bob apple): Grasp failed" in run.stdout


def test_keys_create_opens_the_database_it_is_told_and_says_which(tmp_path: Path, monkeypatch, capsys) -> None:  # noqa: ANN001
    monkeypatch.chdir(tmp_path)  # run elsewhere than the service: ./var must not be made
    there = tmp_path / "service-data"
    assert main(["keys", "create", "--role", "submit", "--data-dir", str(there)]) == 0
    out = capsys.readouterr()
    key = out.out.strip()
    assert key.startswith("meco_") and str((there / "meco.db").resolve()) in out.err and "tenant default" in out.err
    assert not (tmp_path / "var").exists()
    with sqlite3.connect(there / "meco.db") as db:
        assert db.execute("SELECT count(*) FROM api_keys WHERE role = 'submit'").fetchone() == (1,)


def test_migrate_brings_the_named_database_to_the_head(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    assert main(["migrate", "--data-dir", str(tmp_path)]) == 0
    assert "is at the head migration" in capsys.readouterr().err
    with sqlite3.connect(tmp_path / "meco.db") as db:
        (head,) = db.execute("SELECT version_num FROM alembic_version").fetchone()
    assert head == sorted(p.name.split("_")[0] for p in (Path(__file__).parents[2] / "migrations" / "versions")
                          .glob("0*.py"))[-1]

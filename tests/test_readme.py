"""The README's tour and every Python block in docs/ run as written against a fresh embedded service: the first
task is planned by the LLM, the same task again is served as identical, a near one by the S-Planner, and neither
of those asks the LLM."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

from tests.embedded import running_service

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def _blocks(path: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", path.read_text(), flags=re.S)


def _run(code: str, where: Path, tmp_path: Path, standin_url: str) -> str:
    """A block as a user would run it, on a fresh embedded service: its output."""
    with running_service(tmp_path, standin_url) as svc:
        code = code.replace("http://127.0.0.1:8000", svc.url).replace("<the submit key>", svc.submit_key)
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(code, str(where), "exec"), {})
    return out.getvalue()


def test_the_docs_have_no_python_block_this_file_does_not_run() -> None:
    held = {p.relative_to(ROOT).as_posix(): len(_blocks(p)) for p in [README, *sorted((ROOT / "docs").rglob("*.md"))]}
    assert {p: n for p, n in held.items() if n} == {"README.md": 1, "docs/sdk.md": 1}


def test_the_sdk_page_runs_a_task_then_a_near_one_from_the_cache(tmp_path, standin_url) -> None:
    (code,) = _blocks(ROOT / "docs" / "sdk.md")
    *_, first, near = _run(code, ROOT / "docs" / "sdk.md", tmp_path, standin_url).splitlines()
    assert first.split()[:1] == ["llm"] and int(first.split()[1]) > 0
    assert near.split()[:3] == ["succeeded", "s_planner", "0"] and float(near.split()[3]) > 0


def test_the_readme_tour_runs_and_shows_a_miss_then_two_hits(tmp_path, standin_url) -> None:
    (code,) = _blocks(README)
    *_, first, again, near = _run(code, README, tmp_path, standin_url).splitlines()
    assert first.split()[:2] == ["succeeded", "llm"] and int(first.split()[2]) > 0
    assert again.split()[:3] == ["succeeded", "identical", "0"]
    assert near.split()[:3] == ["succeeded", "s_planner", "0"]

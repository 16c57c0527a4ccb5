"""The README's tour runs as written against a fresh embedded service: the first task is planned by the LLM, the
same task again is served as identical, a near one by the S-Planner, and neither of those asks the LLM."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

from tests.embedded import running_service

README = Path(__file__).resolve().parents[1] / "README.md"


def _tour() -> str:
    (code,) = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)  # the README has one
    return code


def test_the_readme_tour_runs_and_shows_a_miss_then_two_hits(tmp_path, standin_url) -> None:
    with running_service(tmp_path, standin_url) as svc:
        code = _tour().replace("http://127.0.0.1:8000", svc.url).replace("<the submit key>", svc.submit_key)
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(code, str(README), "exec"), {})
    *_, first, again, near = out.getvalue().splitlines()
    assert first.split()[:2] == ["succeeded", "llm"] and int(first.split()[2]) > 0
    assert again.split()[:3] == ["succeeded", "identical", "0"]
    assert near.split()[:3] == ["succeeded", "s_planner", "0"]

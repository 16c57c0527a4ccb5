"""The controller example, run as a user would against the embedded service."""

from __future__ import annotations

import re
import subprocess
import sys

from tests.embedded import running_service


def test_controller_prints_each_robots_trajectory(tmp_path, standin_url) -> None:
    with running_service(tmp_path, standin_url) as svc:
        run = subprocess.run([sys.executable, "-m", "clients.examples.controller", "--url", svc.url, "--key",
                              svc.submit_key, "--family", "pack_grocery", "--seed", "3"],
                             capture_output=True, text=True, timeout=600, check=False)
    assert run.returncode == 0, run.stdout + run.stderr
    out = run.stdout
    assert re.search(r"^task [0-9a-f]{32}: succeeded, source llm, \d+ steps", out, flags=re.M)
    assert re.search(r"^step 1: Alice (PICK|WAIT)", out, flags=re.M)
    assert re.search(r"^  alice: \d+ points over [\d.]+ s, joints rail, shoulder_pan", out, flags=re.M)
    assert re.search(r"^  bob: \d+ points over [\d.]+ s, joints rail, joint1", out, flags=re.M)
    assert re.search(r"^    t=\s*0.00 s  q=\[[+-]\d\.\d{3}, ", out, flags=re.M)
    assert "grasps" in out and "releases" in out

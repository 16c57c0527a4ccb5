"""The controller example, run as a user would against the embedded service: each robot's JointTrajectory per
step with its controller's joint names, grasp times, and the plot."""

from __future__ import annotations

import re
import subprocess
import sys

from tests.embedded import running_service


def test_controller_prints_each_robots_trajectory_and_plots_one(tmp_path, standin_url) -> None:
    png = tmp_path / "step.png"
    with running_service(tmp_path, standin_url) as svc:
        run = subprocess.run([sys.executable, "-m", "clients.examples.controller", "--url", svc.url, "--key",
                              svc.submit_key, "--family", "pack_grocery", "--seed", "3", "--plot", str(png)],
                             capture_output=True, text=True, timeout=600, check=False)
    assert run.returncode == 0, run.stdout + run.stderr
    out = run.stdout
    assert re.search(r"^task [0-9a-f]{32}: succeeded, source llm, \d+ steps", out, flags=re.M)
    assert re.search(r"^step 1: [\d.]+ s$", out, flags=re.M)
    assert re.search(r"^  Alice (PICK|WAIT)\S*.*: JointTrajectory of \d+ points, joints rail_joint, shoulder_pan_joint",
                     out, flags=re.M)
    assert re.search(r"^  Bob .*joints rail_joint, panda_joint1, ", out, flags=re.M)
    assert re.search(r"^    t=\s*0.00 s  q=\[[+-]\d\.\d{3}, .*\]  qd=\[\+0\.000, ", out, flags=re.M)
    assert re.search(r"at t=\d+\.\d\d s (Alice|Bob) grasps", out) and " releases " in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000

"""The controller example, run as a user would against the embedded service: each robot's JointTrajectory per
step with its controller's joint names and grasp times, followed in the example's own MuJoCo process with the
export's tolerances, the plan as followed sent to the validator, and the plot."""

from __future__ import annotations

import re
import subprocess
import sys

from sqlalchemy import update

from tests.embedded import running_service
from worker.storage.models import JobRow

FLOAT = r"(\d+\.\d{4})"


def _controller(svc, *args: str) -> subprocess.CompletedProcess:  # noqa: ANN001
    return subprocess.run([sys.executable, "-m", "clients.examples.controller", "--url", svc.url, "--key",
                           svc.submit_key, *args], capture_output=True, text=True, timeout=600, check=False)


def test_controller_follows_each_robots_trajectory_and_the_validator_accepts_it(tmp_path, standin_url) -> None:
    png, failed_png = tmp_path / "step.png", tmp_path / "failed.png"
    with running_service(tmp_path, standin_url) as svc:
        run = _controller(svc, "--family", "pack_grocery", "--seed", "3", "--plot", str(png))
        task_id = re.search(r"^task ([0-9a-f]{32}): ", run.stdout, flags=re.M).group(1)
        with svc.runtime.sessions.begin() as s:  # the same task as if it had failed after its steps ran
            s.execute(update(JobRow).where(JobRow.id == task_id).values(
                status="failed", error="the task is not complete after the last step (8 executed): apple is not "
                                       "in the bin", error_code="PLANNING_FAILED"))
        failed = _controller(svc, "--task", task_id, "--plot", str(failed_png))
    assert failed.returncode == 1 and "the task failed (PLANNING_FAILED): the task is not complete after the last " \
        "step (8 executed): apple is not in the bin" in failed.stderr, failed.stdout + failed.stderr
    assert "validator on the plan" not in failed.stdout and failed_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert re.search(r"^plot of (Alice|Bob) in step 1: ", failed.stdout, flags=re.M)
    assert run.returncode == 0, run.stdout + run.stderr
    out = run.stdout
    m = re.search(r"^task [0-9a-f]{32}: succeeded, source llm, (\d+) steps", out, flags=re.M)
    assert m, out
    steps = int(m.group(1))
    assert re.search(r"^step 1: [\d.]+ s$", out, flags=re.M)
    assert re.search(r"^  Alice (PICK|WAIT)\S*.*: JointTrajectory of \d+ points, joints rail_joint, shoulder_pan_joint",
                     out, flags=re.M)
    assert re.search(r"^  Bob .*joints rail_joint, panda_joint1, ", out, flags=re.M)
    assert re.search(r"^    t=\s*0.00 s  q=\[[+-]\d\.\d{3}, .*\]  qd=\[\+0\.000, ", out, flags=re.M)
    assert re.search(r"at t=\d+\.\d\d s (Alice|Bob) grasps", out) and " releases " in out
    # Per robot and step: the worst joint's tracking error, a few mrad, within the path tolerance (0.02).
    errors = re.findall(rf"^    followed: tracking error max {FLOAT} (rad|m), RMS {FLOAT} (rad|m) \((\w+), the worst "
                        r"of (7|8) joints\)$", out, flags=re.M)
    assert len(errors) == 2 * steps, out
    assert all(0 < float(rms) <= float(peak) < 0.02 for peak, _, rms, _, _, _ in errors if float(peak) > 1e-3)
    assert max(float(e[0]) for e in errors) > 1e-3  # a controller that did not move would track nothing
    results = re.findall(r"^    FollowJointTrajectory: (\w+) \((.*)\)$", out, flags=re.M)
    assert [r[0] for r in results] == ["SUCCESSFUL"] * 2 * steps, out
    assert any(r[1].startswith("2 goals, each within goal_tolerance at most ") for r in results)  # cut at a release
    assert re.search(rf"^followed {steps} steps in MuJoCo \(Alice ur5e_gripper, Bob panda; [\d.]+ s simulated in "
                     rf"[\d.]+ s\): worst tracking error {FLOAT} (rad|m), (Alice|Bob) \w+ in step \d+$", out,
                     flags=re.M)
    assert f"FollowJointTrajectory goals met: {2 * steps} of {2 * steps} (robot and step)" in out
    assert re.search(rf"^validator on the plan as followed \(validation [0-9a-f]{{32}}\): succeeded, valid True, "
                     rf"success True, {steps} steps checked, reasons: none$", out, flags=re.M), out
    assert re.search(r"^plot of (Alice|Bob) in step 1: ", out, flags=re.M)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000

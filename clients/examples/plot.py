"""One robot through one step, as a PNG: each joint commanded against followed, and the tracking error."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from clients.examples.follow import StepFollowed  # noqa: E402
from service.public import RobotTrajectoryPublic  # noqa: E402

MILLI = 1000.0  # the error axis in mrad (mm on a rail)


def plot(title: str, robot: RobotTrajectoryPublic, followed: StepFollowed, out: Path) -> None:
    """Commanded (dashed) and followed (solid) positions over the step's time, the holds at its grasps included;
    below, followed minus commanded; the pieces' goals end at the dotted lines, where the gripper acts."""
    t, q_cmd, q = followed.timeline()
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(8, 6), height_ratios=(3, 2))
    for j, name in enumerate(robot.joint_trajectory.joint_names):
        (line,) = top.plot(t, q[:, j], lw=1.2, label=name)
        top.plot(t, q_cmd[:, j], ls="--", lw=0.8, color=line.get_color())
        bottom.plot(t, (q[:, j] - q_cmd[:, j]) * MILLI, lw=0.9, color=line.get_color())
    for t0 in followed.starts[1:]:
        for ax in (top, bottom):
            ax.axvline(t0, color="k", ls=":", lw=1)
    tol = robot.path_tolerance[0].position * MILLI
    bottom.axhline(tol, color="r", lw=0.8)
    bottom.axhline(-tol, color="r", lw=0.8)
    if abs(q - q_cmd).max() * MILLI < tol:  # else matplotlib's own limits, to show how far past it
        bottom.set_ylim(-1.2 * tol, 1.2 * tol)
    top.set_ylabel("position [rad, m]: followed, --- commanded")
    bottom.set_ylabel("tracking error [mrad, mm]")
    bottom.set_xlabel("time from the step's start [s]")
    top.set_title(title, fontsize=10)
    top.legend(fontsize=7, ncol=2, loc="best")
    bottom.text(t[-1], tol, "path_tolerance", color="r", fontsize=7, ha="right", va="bottom")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)

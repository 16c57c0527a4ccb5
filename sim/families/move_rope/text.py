"""Move Rope's prompt texts and scene description: groove ends, rope ends, the wall's top corners and the
grippers as coordinates, and the parsing of that text back into a SceneState."""

from __future__ import annotations

import math
import re

import numpy as np

from sim.families.common import POINT, gripper_lines, read_gripper
from sim.families.family import PromptTexts
from sim.families.move_rope.layout import ENDS, GROOVE_ENDS, HEIGHT_LIMITS, wall_corners
from sim.geometry import quat_from_yaw
from sim.state import ObjectState, SceneState
from sim.task import ObjectPose

TEXTS = PromptTexts(
    task_context=(
        "[Task Description]\nTwo robots, Alice and Bob, each hold a gripper. Together they must move a rope "
        "lying on the table over an obstacle wall and put it into the groove: one rope end at each groove end. "
        "Alice stands at the front of the table and Bob at the back; both can reach the whole table. The rope "
        "is heavy for one robot: they must PICK both ends in the same step and PUT both ends in the same step, "
        "keeping about the rope's length (0.7) between their grippers."),
    action_options=(
        "[Action Options]\n1) PICK <rope_front_end or rope_back_end> PATH <path>: grasp one end of the rope, "
        "only when your gripper is empty; both robots PICK together, one end each.\n"
        "2) PUT <rope end> <groove_left_end or groove_right_end> PATH <path>: carry the end you hold to a groove "
        "end and let go; both robots PUT together, one groove end each.\n"
        "Only PICK and PUT are supported: both robots act in every step."),
    output_example=(
        "NAME Alice ACTION PICK rope_front_end PATH [(0.00, 0.10, 0.50), (-0.30, 0.25, 0.50), "
        "(-0.60, 0.40, 0.50), (-0.90, 0.50, 0.40), (-1.10, 0.50, 0.25)]\n"
        "NAME Bob ACTION PICK rope_back_end PATH [...]"),
    path_instruction=(
        "[How to plan PATH]\nPlan the gripper positions from your current gripper position to the target: "
        "smooth and evenly spaced, clear of the other robot and the table, below 0.55 and above the table "
        "height 0.25 except at the rope. If IK failed, choose more reachable points; if a collision is "
        "reported, move the path away from the named bodies; if the path is uneven, make the distances "
        "between points equal."),
    path_notes=(
        "The wall stands between the rope and the groove: carry the rope over it with your gripper at least "
        "0.1 above the wall's top corners, and put the rope down only at the groove ends. Move together with "
        "the other robot, side by side along the rope, so that the rope neither stretches nor drops."),
    agent_note="Both robots act in every step: PICK the two rope ends together, then PUT them together.",
)


def _yaw(quat: np.ndarray) -> float:
    return 2.0 * math.atan2(float(quat[3]), float(quat[0]))


def describe(state: SceneState, agents: tuple[str, ...]) -> str:
    """The scene as the prompt states it: height limits, groove ends, rope ends, wall top corners, grippers."""
    lines = ["[Scene description]",
             f"robots must move lower than {HEIGHT_LIMITS[1]} but higher than table height {HEIGHT_LIMITS[0]}"]
    for g, (x, y, z) in GROOVE_ENDS.items():
        lines.append(f"{g}: ({x:.2f}, {y:.2f}, {z:.2f})")
    for e in ENDS:
        p = state.objects[e].position
        lines.append(f"{e}: ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f})")
    wall = state.obstacles.get("obstacle_wall")
    if wall is not None:
        pose = ObjectPose(tuple(wall.position), _yaw(wall.quat))
        for side, c in zip(("front", "back"), wall_corners(pose), strict=True):
            lines.append(f"obstacle_wall_{side}_top: ({c[0]:.2f}, {c[1]:.2f}, {c[2]:.2f})")
    lines += gripper_lines(state, agents)
    return "\n".join(lines)


def parse_description(text: str, family: str, agents: tuple[str, ...]) -> SceneState:
    """Rope ends and grippers back from their coordinates; the rope counts as lying on the table."""
    end_re = re.compile(rf"^(rope_\w+_end|obstacle_wall_\w+_top): {POINT}$")
    identity = np.array([1.0, 0, 0, 0])
    objects: dict[str, ObjectState] = {}
    held: dict[str, str | None] = {}
    ee: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for line in text.splitlines():
        m = end_re.match(line.strip())
        if m:
            objects[m.group(1)] = ObjectState(np.array([float(m.group(k)) for k in (2, 3, 4)]), identity,
                                              frozenset({"table"}))
        read_gripper(line, agents, ee, held)
    missing = [e for e in ENDS if e not in objects] + [a for a in agents if a not in ee]
    if missing:
        raise ValueError(f"scene description of {family} lacks {', '.join(missing)}")
    front_top, back_top = (objects.pop(f"obstacle_wall_{side}_top", None) for side in ("front", "back"))
    obstacles = {}
    if front_top is not None and back_top is not None:
        front, back = front_top.position, back_top.position
        centre = (front + back) / 2 - np.array([0, 0, 0.25])
        obstacles["obstacle_wall"] = ObjectState(centre, quat_from_yaw(math.atan2(front[0] - back[0],
                                                                                  back[1] - front[1])),
                                                 frozenset())
    mid = (objects[ENDS[0]].position + objects[ENDS[1]].position) / 2
    objects["rope"] = ObjectState(mid, identity, frozenset({"table"}))
    return SceneState(objects, held, ee, obstacles)

"""Toy Stack: two arms bolted to the table (robots asked for without their rails) stack block_a on block_b,
then Bob puts the cap he has held since t = 0 on top. A hinged lid on a chest stands by. Low overlap: each
block lies in the west or the east region. Its own verbs (STACK, and PLACE for the cap) and its own subtasks
prove the family contract; it is registered only through the `meco.families` entry point group."""

from __future__ import annotations

import math
import re

import mujoco
import numpy as np

from sim.families.bodies import Hinged, Welded
from sim.families.common import hand_rules, top_grasp_quats
from sim.families.family import AgentSpec, Family, MemoDefaults, Phase, PromptTexts, Target
from sim.families.grammar import Grammar
from sim.families.profile import ErrorModel, StandinProfile
from sim.families.subtasks import Measure, phase_goals, pick_place_measures
from sim.geometry import yaw_from_quat
from sim.plan import WAIT, Action, Point, Step
from sim.scene import TABLE_TOP_Z
from sim.state import ObjectState, SceneState
from sim.task import ObjectPose, TaskSpec

BLOCK = 0.05  # [m] edge of a block
REGIONS = {"west": (-0.36, 0.45), "east": (-0.06, 0.45)}  # sampling squares' centres [m]
REGION_SPLIT_X = -0.21
SAMPLE_HALF = 0.05  # [m] half side of a sampling square
GRASP_DEPTH = 0.015  # [m] tcp below a block's top face
DROP = 0.012  # [m] a block or the cap is released this far above what it lands on
LIFT = 0.08  # [m] how far a gripper rises after a release
CAP_HALF = (0.03, 0.03, 0.01)
CAP_BELOW_TCP = 0.012  # [m] the cap's centre below Bob's tcp while he holds it
CHEST = (0.85, 0.5)  # [m] where the chest with the hinged lid stands
CHEST_HALF = (0.08, 0.06, 0.05)
STACKED_XY = 0.03  # [m] block_a counts as stacked this near above block_b
POST_HALF = (0.02, 0.02, 0.1)  # the obstacle a task may place: a post, by default out of everyone's way
POST_DEFAULT = (0.6, 0.25)
X_LINE = re.compile(r"^(block_a|block_b): \((-?[\d.]+), (-?[\d.]+), (-?[\d.]+)\), (on table|on block_b|held by \w+)$")


def _lift(place: Target) -> Phase:
    """Straight up from a release, so the open gripper leaves what it let go of before heading home."""
    x, y, z = place.position
    return Phase(Target((x, y, z + LIFT)))


def _stacked(state: SceneState) -> bool:
    a, b = state.objects["block_a"], state.objects["block_b"]
    near = math.hypot(*(a.position[:2] - b.position[:2])) < STACKED_XY
    return "block_b" in a.touching and near and state.holder("block_a") is None


def _capped(state: SceneState) -> bool:
    return "block_a" in state.objects["cap"].touching and state.holder("cap") is None


class Toy(Family):
    name = "toy"
    overlap = "low"
    agents = (
        AgentSpec("Alice", "ur5e_gripper", (-0.2, -0.15, 0.10), (-1.0, -0.2, 0.16), (0.4, 0.9, 1.0), rail=False),
        AgentSpec("Bob", "panda", (-0.2, 1.05, 0.10), (-0.8, 0.1, 0.16), (0.6, 1.3, 1.0), rail=False),
    )
    objects = ("block_a", "block_b")
    bodies = (Welded("cap", "Bob", (0.0, 0.0, -CAP_BELOW_TCP)), Hinged("lid", 0.0))
    grammar = Grammar(verbs=("STACK", "PLACE", WAIT), arity={"STACK": 2, "PLACE": 2, WAIT: 0}, compound=None)
    standin = StandinProfile(errors=ErrorModel(0.5, 0.5), mistakes=("wrong_target", "missing_line"),
                             wrong_targets={"block_a": ("cap",), "cap": ("block_b",)})
    support_bodies = ("table", "chest")
    obstacle_names = ("post",)
    max_steps = 4
    memo = MemoDefaults(k=10, eps=0.05)
    texts = PromptTexts(
        task_context=(
            "[Task Description]\nTwo robot arms bolted to a table, Alice at the front and Bob at the back, build "
            "a toy stack: block_a goes on top of block_b, then the cap Bob holds goes on top of block_a."),
        action_options=(
            "[Action Options]\n1) STACK <block> <block>: pick up the first block and put it on the second.\n"
            "2) PLACE cap <block>: put the cap you hold on a block.\n3) WAIT: do nothing this round."),
        output_example=(
            "NAME Alice ACTION STACK block_x block_y\nNAME Bob ACTION WAIT"),
        agent_goals={"Alice": "stack block_a on block_b", "Bob": "put the cap on block_a once it is stacked"},
        agent_note="Only a robot with an empty gripper can STACK; the cap goes on last.",
    )

    def build(self, spec: mujoco.MjSpec) -> None:
        box = mujoco.mjtGeom.mjGEOM_BOX
        for name, rgba, x in (("block_a", [0.85, 0.2, 0.2, 1], -1.2), ("block_b", [0.2, 0.35, 0.85, 1], -1.0)):
            body = spec.worldbody.add_body(name=name, pos=[x, -0.6, 1.0])
            body.add_freejoint(name=name)
            body.add_geom(type=box, size=[BLOCK / 2] * 3, density=2000, rgba=rgba)
        cap = spec.worldbody.add_body(name="cap", pos=[-0.8, -0.6, 1.0])
        cap.add_freejoint(name="cap")
        cap.add_geom(type=box, size=list(CAP_HALF), mass=0.05, rgba=[0.95, 0.8, 0.1, 1])
        post = spec.worldbody.add_body(name="post", pos=[*POST_DEFAULT, TABLE_TOP_Z + POST_HALF[2]], mocap=True)
        post.add_geom(type=box, size=list(POST_HALF), rgba=[0.3, 0.3, 0.3, 1])
        chest = spec.worldbody.add_body(name="chest", pos=[*CHEST, TABLE_TOP_Z + CHEST_HALF[2]])
        chest.add_geom(type=box, size=list(CHEST_HALF), rgba=[0.5, 0.35, 0.2, 1])
        # The lid turns about the chest's back top edge (world x); at angle 0 it lies on the chest. (MjSpec takes
        # joint ranges in degrees.)
        lid = chest.add_body(name="lid", pos=[0, CHEST_HALF[1], CHEST_HALF[2]])
        lid.add_joint(name="lid", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[-1, 0, 0],
                      range=[math.degrees(-0.2), math.degrees(1.6)], damping=2)
        lid.add_geom(type=box, size=[CHEST_HALF[0], CHEST_HALF[1], 0.006], pos=[0, -CHEST_HALF[1], 0.0065],
                     mass=0.2, rgba=[0.6, 0.45, 0.25, 1])

    def sample(self, seed: int) -> TaskSpec:
        rng = np.random.default_rng(seed)
        order = ("west", "east") if rng.random() < 0.5 else ("east", "west")
        objects = {}
        for block, region in zip(self.objects, order, strict=True):
            cx, cy = REGIONS[region]
            x, y = (float(c + rng.uniform(-SAMPLE_HALF, SAMPLE_HALF)) for c in (cx, cy))
            objects[block] = ObjectPose((x, y, TABLE_TOP_Z + BLOCK / 2), float(rng.uniform(0, 2 * math.pi)))
        return TaskSpec(self.name, objects, seed=seed)

    def region_of(self, obj: str, position: Point) -> str:
        return "west" if position[0] < REGION_SPLIT_X else "east"

    def grasp_point(self, state: SceneState, agent: str, obj: str) -> Point:
        p = state.objects[obj].position
        return (float(p[0]), float(p[1]), float(p[2] + BLOCK / 2 - GRASP_DEPTH))

    def expand(self, state: SceneState, agent: str, action: Action) -> list[Phase]:
        if action.verb == "STACK" and action.obj in self.objects and action.target in self.objects:
            o, under = state.objects[action.obj], state.objects[action.target]
            pick = Target(self.grasp_point(state, agent, action.obj),
                          top_grasp_quats(yaw_from_quat(o.quat), 4, state.ee[agent][1]))
            z = under.position[2] + BLOCK / 2 + BLOCK - GRASP_DEPTH + DROP
            place = Target((float(under.position[0]), float(under.position[1]), float(z)))
            return [Phase(pick, grasp=action.obj), Phase(place, release=action.obj), _lift(place), Phase(home=True)]
        if action.verb == "PLACE" and action.obj == "cap" and action.target in self.objects:
            top = state.objects[action.target].position + np.array([0, 0, BLOCK / 2])
            z = top[2] + DROP + CAP_HALF[2] + CAP_BELOW_TCP
            place = Target((float(top[0]), float(top[1]), float(z)))
            return [Phase(place, release="cap"), _lift(place), Phase(home=True)]
        return []

    def rule_violations(self, state: SceneState, step: Step) -> list[str]:
        out = []
        for agent, act in step.actions.items():
            if act.verb == "STACK":
                if state.held.get(agent):
                    out.append(f"{agent} is already holding an object {state.held[agent]}, it can't STACK {act.obj}")
                elif (act.obj, act.target) != ("block_a", "block_b"):
                    out.append(f"{agent}'s ACTION is invalid, only block_a can be stacked, and only on block_b")
            elif act.verb == "PLACE":
                if act.obj != "cap" or act.target != "block_a":
                    out.append(f"{agent}'s ACTION is invalid, only the cap can be placed, and only on block_a")
                elif not _stacked(state):
                    out.append(f"{agent}'s ACTION is invalid, block_a must be stacked on block_b before the cap")
        if all(a.verb == WAIT for a in step.actions.values()):
            out.append("You can't all WAIT. The task is not complete, at least one robot should be acting.")
        return out + hand_rules(state, step, self.movable)

    def success(self, state: SceneState) -> bool:
        return _stacked(state) and _capped(state)

    def s_base(self, task: TaskSpec) -> int:
        return 2

    def expert_step(self, state: SceneState) -> Step | None:
        if not _stacked(state):
            return Step({"Alice": Action("STACK", "block_a", "block_b"), "Bob": Action(WAIT)})
        if state.holder("cap") == "Bob":
            return Step({"Alice": Action(WAIT), "Bob": Action("PLACE", "cap", "block_a")})
        return None

    def measures(self, step: Step) -> dict[str, Measure]:
        """PLACE as the default has it (the cap carried from where Bob holds it); STACK reaches its block."""
        out = pick_place_measures(step)
        goals = phase_goals(step)
        for agent, act in step.actions.items():
            if act.verb == "STACK" and act.obj and agent in goals:
                out[agent] = Measure("STACK", act.obj, True, True)
        return out

    def describe(self, state: SceneState) -> str:
        lines = ["[Scene description]"]
        for block in self.objects:
            p = state.objects[block].position
            holder = state.holder(block)
            where = f"held by {holder}" if holder else "on block_b" if block == "block_a" and _stacked(state) \
                else "on table"
            lines.append(f"{block}: ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}), {where}")
        lines.append(f"lid: {'open' if (state.objects['lid'].angle or 0.0) > 0.2 else 'closed'}")
        for a in self.agents:
            held = state.held.get(a.name)
            lines.append(f"{a.name}'s gripper is {'holding ' + held if held else 'empty'}")
        return "\n".join(lines)

    def parse_description(self, text: str) -> SceneState:
        """Blocks back from their coordinates (touching what the text says), grippers' holds; orientations and
        end effectors are not in the text."""
        identity = np.array([1.0, 0, 0, 0])
        objects, held = {}, {}
        for line in text.splitlines():
            m = X_LINE.match(line.strip())
            if m:
                touching = frozenset({"block_b"} if m.group(5) == "on block_b" else {"table"})
                position = np.array([float(m.group(k)) for k in (2, 3, 4)])
                objects[m.group(1)] = ObjectState(position, identity, touching)
            for a in self.agents:
                if line.startswith(f"{a.name}'s gripper is "):
                    rest = line.split(" is ", 1)[1].split()
                    held[a.name] = rest[1] if rest[0] == "holding" else None
        missing = [b for b in self.objects if b not in objects] + [a.name for a in self.agents if a.name not in held]
        if missing:
            raise ValueError(f"scene description of {self.name} lacks {', '.join(missing)}")
        cap_on = "block_a" if held.get("Bob") != "cap" else "Bob"
        objects["cap"] = ObjectState(np.zeros(3), identity, frozenset({cap_on}))
        objects["lid"] = ObjectState(np.zeros(3), identity, frozenset({"chest"}), 0.0)
        ee = {a.name: (np.zeros(3), identity) for a in self.agents}
        return SceneState(objects, held, ee)

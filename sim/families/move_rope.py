"""Move Rope (RoCoBench task_rope; facts section 3): Alice and Bob lift a 0.72 m rope by its two ends, carry it
together over a wall whose pose each task draws, and lay it into a groove. High overlap: similarity by alpha.

The rope is a chain of 25 capsule bodies joined by ball joints (the facts' spacing 0.03 m, radius 0.01, 0.01 kg a
link, friction 0.1, condim 1, bending damping 0.005, armature 0.01), not a 1-D flexcomp: MuJoCo 4 has neither
`<composite>` nor the elasticity plugin, and a flex's contacts carry no geom ids, which the twin's contact
bookkeeping (touching, shove watch, collision masks) reads. With both ends welded to the two hands (welds at a
point, facts 3.3) the chain stays within a millimetre of its length, over seeds 0-29 (see tests/sim)."""

from __future__ import annotations

import math
import re

import mujoco
import numpy as np

from sim.families.bodies import CableEnd
from sim.families.common import POINT, even_path, gripper_lines, hand_rules, read_gripper
from sim.families.family import AgentSpec, Family, MemoDefaults, Phase, PromptTexts, SceneParam, Target
from sim.families.grammar import Grammar
from sim.families.profile import ErrorModel, StandinProfile
from sim.families.subtasks import Measure, phase_goals
from sim.geometry import quat_from_yaw
from sim.plan import WAIT, Action, Point, Step
from sim.state import ObjectState, SceneState
from sim.task import ObjectPose, TaskSpec

LINKS = 25
SPACING = 0.03  # [m] between link centres: 0.72 m from the first to the last
LINK_RADIUS = 0.01
LINK_MASS = 0.01  # [kg]
ENDS = ("rope_front_end", "rope_back_end")  # the first and the last link's centre (CB0, CB24)
GROOVE = (0.6, 0.5, 0.16)  # groove body origin (facts 3.2)
GROOVE_WALLS = ("groove_wall_front", "groove_wall_back")
GROOVE_ENDS = {"groove_left_end": (0.2, 0.5, 0.36), "groove_right_end": (1.0, 0.5, 0.36)}
WALL_HALF = (0.03, 0.30, 0.08)
WALL_CLEARANCE = 0.1  # [m] the hands keep this far from the wall in planning (facts 3.2: pair margin 0.1)
SUCCESS_XY = 0.2  # [m]
HEIGHT_LIMITS = (0.25, 0.55)  # what the prompt asks the grippers to keep within (facts 3.7)
GRASP_LIFT = 0.012  # [m] end-effector site above a rope end's centre when grasping it (the fingers clear the table)
CARRY_OVER_WALL = 0.12  # [m] the expert's hands above the wall's top face (58 of 60 MeCoBench seeds solved)
CARRY_Z = 0.54  # [m] the expert's travel height with no wall: over the highest wall either sampler puts (0.42)
PUT_Z = 0.27  # [m] where an end is let go, above its groove end (the groove walls top at 0.24)
PUT_INSET = 0.07  # [m] the expert puts each end this far inside its groove end: the rope hangs slack (0.66 m)
PATH_POINTS = 5
TABLE_EDGES_Y = (0.14, 0.86)  # [m] the table's front and back edges (0.1, 0.9), 4 cm inside
HANGING_Z = 0.15  # [m] a rope end's centre below the table top: it hangs off the table
# Reset physics (facts 3.4, step 5): a push up on one link curves the rope, then it settles.
PUSH_STEPS, SETTLE_STEPS = 150, 350
REST_STEPS, REST_SPEED = 1000, 0.01  # at most 2 s more, until no rope joint moves faster [m/s, rad/s]
PUSH_LINKS, PUSH_FORCES = (8, 15), (1.0, 1.4)  # the links the sampler pushes, and its force range [N]
DEFAULT_PUSH = (12, 1.2)  # link, force [N] of a task that states neither
# MeCoBench's wall centre height (our reading of "within a predefined range"): top 0.23 to 0.42 m, RoCoBench's
# 0.28 to 0.38; the highest keeps the expert's carry (0.54) under the prompt's 0.55. The expert carries
# CARRY_OVER_WALL above the top, so a wall 2 cm higher than a cached task's cuts that task's carry paths (the
# hands keep WALL_CLEARANCE from it): the one way a rope task is dissimilar here. Its centre stays above the
# table top, as the service asks of every pose.
WALL_Z = (0.15, 0.34)
# A PATH point the stand-in moves into the wall: at the groove's centre line, within WALL_CLEARANCE of any sampled
# wall's top.
WALL_MISTAKE = ((-0.08, 0.5, 0.22), (-0.07, 0.5, 0.22))


def link_name(i: int) -> str:
    return "rope" if i == 0 else f"rope_link{i}"


def draw_scene(rng: np.random.Generator) -> tuple[ObjectPose, tuple[int, float], ObjectPose]:
    """The facts' draws in their order (3.4): rope position and yaw, the pushed link and its force, the wall."""
    x, y, z = (float(v) for v in rng.uniform((-1.3, 0.45, 0.2), (-1.2, 0.6, 0.2)))
    yaw = float(rng.uniform(-math.pi / 6, math.pi / 6))
    if abs(yaw) > 0.3:
        x = -1.1
    # A deliberate fix of the facts' sampler: a rope whose far end would lie past the table's back or front edge
    # (root y 0.6 and yaw pi/6 reach y 0.96; y 0.45 and -pi/6, 0.09) is moved across until that end lies 4 cm
    # inside it; a hanging end cannot be grasped from above without the fingers meeting the table's edge.
    y_far = y + (LINKS - 1) * SPACING * math.sin(yaw)
    y -= max(0.0, y_far - TABLE_EDGES_Y[1]) - max(0.0, TABLE_EDGES_Y[0] - y_far)
    link = int(rng.integers(PUSH_LINKS[0], PUSH_LINKS[1] + 1))
    force = float(rng.uniform(*PUSH_FORCES))
    wx, wz = float(rng.uniform(-0.15, 0.0)), float(rng.uniform(0.20, 0.30))
    wall_yaw = float(rng.uniform(-math.pi / 5, math.pi / 5))
    return ObjectPose((x, y, z), yaw), (link, force), ObjectPose((wx, 0.5, wz), wall_yaw)


def draw_mecobench(rng: np.random.Generator) -> tuple[ObjectPose, tuple[int, float], ObjectPose]:
    """MeCoBench's rope and wall "within a predefined range" (appendix): the facts' draws, with the wall's
    height anywhere in WALL_Z."""
    rope, push, wall = draw_scene(rng)
    x, y, _ = wall.position
    return rope, push, ObjectPose((x, y, float(rng.uniform(*WALL_Z))), wall.yaw)


def wall_corners(pose: ObjectPose) -> tuple[Point, Point]:
    """The wall's front and back top sites (facts 3.2: local (0, -+0.30, +0.25)) in the world."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    x, y, z = pose.position
    return ((x + 0.3 * s, y - 0.3 * c, z + 0.25), (x - 0.3 * s, y + 0.3 * c, z + 0.25))




class MoveRope(Family):
    name = "move_rope"
    overlap = "high"
    agents = (
        AgentSpec("Alice", "ur5e_gripper", (-0.4, -0.2, 0.15), (-1.4, -0.4, 0.0), (1.6, 1.5, 1.0)),
        AgentSpec("Bob", "panda", (-0.5, 1.1, 0.10), (-1.3, 0.0, 0.0), (1.6, 1.5, 1.0)),
    )
    objects = ("rope",)
    bodies = (CableEnd(ENDS[0], "rope"), CableEnd(ENDS[1], "rope"))
    two_handed = ("rope",)
    touchable = ("rope",)  # facts 3.5: the rope may touch every link of both robots
    hand_clearance = {"obstacle_wall": WALL_CLEARANCE}
    obstacle_names = ("obstacle_wall",)
    # The push that curves the rope at reset (facts 3.4, step 5): the rope's pose alone does not say its shape.
    scene_params = (SceneParam("push_link", 1, LINKS - 2, DEFAULT_PUSH[0], integer=True),
                    SceneParam("push_force", 0.0, 2.0, DEFAULT_PUSH[1]))
    # The wall is compared by replaying the reference's paths against it (collision checking in alpha), at any
    # distance: a wall that moved off the cached paths leaves them reusable.
    obstacle_tolerance = math.inf
    grammar = Grammar(verbs=("PICK", "PUT", WAIT), path_verbs=("PICK", "PUT", WAIT), path_points=PATH_POINTS,
                      compound=None)
    # Calibrated with RoCo (Table 1's planner) against Table 1's "w/o S-Planner" row (DeepSeek-V3: 0.78), on
    # MeCoBench's walls: fix rate 0.075 gave plain RoCo 25/30 (the README's calibration table). On a lower wall range
    # tried first (centres 0.08 to 0.30) 0.057, the rate fitted on RoCoBench's walls, gave 19/30, 0.065 21, 0.075 23.
    # No poor plans: every round needs both robots acting, so neither an idle nor a postponed round passes the rules.
    standin = StandinProfile(errors=ErrorModel(0.95, 0.075), walls={"Alice": WALL_MISTAKE, "Bob": WALL_MISTAKE},
                             mistakes=("wall_collision", "lone_actor", "early_release", "missing_line"),
                             early_releases={ENDS[0]: ("PUT", "groove_left_end"), ENDS[1]: ("PUT", "groove_right_end")})
    evenness_threshold = 0.3
    support_bodies = ("table", "groove_bottom") + GROOVE_WALLS
    max_steps = 10  # facts 3.1: the runner means 5 rounds for the rope but misspells the option, so 10 apply
    memo = MemoDefaults(k=40, eta=0.1, tau=0.7)
    texts = PromptTexts(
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

    def build(self, spec: mujoco.MjSpec) -> None:
        box, capsule = mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_CAPSULE
        grey = [0.15, 0.15, 0.15, 1]
        floor = spec.worldbody.add_body(name="groove_bottom", pos=list(GROOVE))
        floor.add_geom(type=box, size=[0.45, 0.08, 0.03], rgba=grey, friction=[1, 0.005, 0.0001])
        # One body per side wall: MuJoCo 4's mid-phase of a body with several geoms skips pairs whose geom contact
        # bits were changed after compiling, as the twin's ghosting of a held rope does (measured: a ghosted rope
        # passed through both walls of one two-geom body, and is stopped by each one-geom body).
        for side, dy in zip(GROOVE_WALLS, (-0.10, 0.10), strict=True):
            wall = spec.worldbody.add_body(name=side, pos=[GROOVE[0], GROOVE[1] + dy, GROOVE[2]])
            wall.add_geom(type=box, size=[0.45, 0.06, 0.08], rgba=[0.25, 0.25, 0.25, 1], friction=[1, 0.005, 0.0001])
        for name, pos in GROOVE_ENDS.items():
            floor.add_site(name=name, pos=[pos[0] - GROOVE[0], pos[1] - GROOVE[1], pos[2] - GROOVE[2]],
                           size=[0.01, 0, 0], rgba=[1, 1, 1, 0.3], group=4)
        wall = spec.worldbody.add_body(name="obstacle_wall", pos=[-0.075, 0.5, 0.25], mocap=True)
        wall.add_geom(type=box, size=list(WALL_HALF), rgba=[0.55, 0.55, 0.58, 1])
        red = [0.78, 0.215, 0.184, 1]
        body = spec.worldbody.add_body(name="rope", pos=[-1.0, 0.5, 0.2])
        body.add_freejoint(name="rope")
        for i in range(LINKS):
            if i > 0:
                body = body.add_body(name=link_name(i), pos=[SPACING, 0, 0])
                body.add_joint(name=f"rope_ball{i}", type=mujoco.mjtJoint.mjJNT_BALL, pos=[-SPACING / 2, 0, 0],
                               damping=0.005, armature=0.01)
            body.add_geom(type=capsule, size=[LINK_RADIUS, SPACING / 2, 0], quat=[0.7071068, 0, 0.7071068, 0],
                          mass=LINK_MASS, friction=[0.1, 0.005, 0.0001], condim=1, rgba=red)
            if i in (0, LINKS - 1):
                body.add_body(name=ENDS[0] if i == 0 else ENDS[1])

    def sample(self, seed: int) -> TaskSpec:
        """MeCoBench: a lower wall as well (draw_mecobench)."""
        return self._scene(seed, *draw_mecobench(np.random.default_rng(seed)))

    def sample_rocobench(self, seed: int) -> TaskSpec:
        """RoCoBench: the facts' ranges and draw order (draw_scene)."""
        return self._scene(seed, *draw_scene(np.random.default_rng(seed)))

    def _scene(self, seed: int, rope: ObjectPose, push: tuple[int, float], wall: ObjectPose) -> TaskSpec:
        link, force = push
        return TaskSpec(self.name, {"rope": rope}, {"obstacle_wall": wall}, seed=seed,
                        params={"push_link": link, "push_force": force})

    def shape_at_reset(self, model: mujoco.MjModel, data: mujoco.MjData, task: TaskSpec) -> int:
        """Facts 3.4 step 5: push one link up (the task's push), then let the rope settle; returns the steps."""
        params = self.stated(task).params
        link, force = int(params["push_link"]), params["push_force"]
        body = model.body(link_name(link)).id
        data.xfrc_applied[body, 2] = force
        for _ in range(PUSH_STEPS):
            mujoco.mj_step(model, data)
        data.xfrc_applied[body, 2] = 0.0
        for _ in range(SETTLE_STEPS):
            mujoco.mj_step(model, data)
        # Then until every link rests (the twin's own settling looks at the root's free joint only).
        root = model.body("rope")
        dofs = slice(int(root.dofadr[0]), int(root.dofadr[0]) + 6 + 3 * (LINKS - 1))  # free joint, then ball joints
        steps = PUSH_STEPS + SETTLE_STEPS
        while steps < PUSH_STEPS + SETTLE_STEPS + REST_STEPS and np.abs(data.qvel[dofs]).max() > REST_SPEED:
            for _ in range(10):
                mujoco.mj_step(model, data)
            steps += 10
        return steps

    def refusal(self, state: SceneState) -> str | None:
        """An end hanging off the table (a scene moved from the sampler's, or submitted so) cannot be picked."""
        low = [f"{e} hangs off the table (z {state.objects[e].position[2]:.3f})" for e in ENDS
               if state.objects[e].position[2] < HANGING_Z]
        return "; ".join(low) or None

    def grasp_point(self, state: SceneState, agent: str, obj: str) -> Point:
        p = state.objects[obj].position
        return (float(p[0]), float(p[1]), float(p[2] + GRASP_LIFT))

    def _grip_quats(self, state: SceneState, agent: str) -> tuple[tuple[float, ...], ...]:
        """Pointing down, fingers across the rope's length (along x): yaw 0 or pi, the nearer first."""
        quats = [tuple(quat_from_yaw(y)) for y in (0.0, math.pi)]
        cur = state.ee[agent][1]
        quats.sort(key=lambda q: -abs(float(np.dot(q, cur))))
        return tuple(quats)

    def put_point(self, groove_end: str, inset: float = PUT_INSET) -> Point:
        x, y, _ = GROOVE_ENDS[groove_end]
        return (x + (inset if x < GROOVE[0] else -inset), y, PUT_Z)

    def expand(self, state: SceneState, agent: str, action: Action) -> list[Phase]:
        path = tuple(action.path or ())
        if action.verb == "PICK" and action.obj in ENDS:
            return [Phase(Target(self.grasp_point(state, agent, action.obj), self._grip_quats(state, agent)), path,
                          grasp=action.obj)]
        if action.verb == "PUT" and action.obj in ENDS and action.target in GROOVE_ENDS:
            return [Phase(Target(self.put_point(action.target)), path, release=action.obj), Phase(home=True)]
        return []

    def rule_violations(self, state: SceneState, step: Step) -> list[str]:
        out = []
        lengths = set()
        targets: dict[str, str] = {}
        for agent, act in step.actions.items():
            if act.verb not in ("PICK", "PUT"):
                out.append(f"{agent}'s ACTION is not supported, only PICK and PUT, and both robots act together")
                continue
            if act.path is None:
                out.append(f"{agent}'s ACTION has no PATH")
            else:
                lengths.add(len(act.path))
            if act.verb == "PUT":
                if act.target not in GROOVE_ENDS:
                    out.append(f"{agent}'s ACTION is invalid, target {act.target} not found")
                elif act.target in targets:
                    out.append(f"{agent} and {targets[act.target]} can't both PUT into {act.target}")
                else:
                    targets[act.target] = agent
                if act.obj in ENDS and state.held.get(agent) != act.obj:
                    out.append(f"{agent} can't PUT {act.obj}, robot {agent} is not in contact with it")
        verbs = {act.verb for act in step.actions.values()}
        if len(step.actions) == len(self.agents) and len(verbs) > 1 and verbs <= {"PICK", "PUT", WAIT}:
            out.append("Alice and Bob must PICK the rope ends together and PUT them together")
        if len(lengths) > 1:
            out.append("Planned PATH must have exact same number of steps for all agents")
        out += hand_rules(state, step, ENDS)
        return out

    def _ends_placed(self, state: SceneState) -> bool:
        a, b = (state.objects[e].position[:2] for e in ENDS)
        left, right = (np.array(GROOVE_ENDS[g][:2]) for g in GROOVE_ENDS)
        straight = np.linalg.norm(a - left) < SUCCESS_XY and np.linalg.norm(b - right) < SUCCESS_XY
        swapped = np.linalg.norm(a - right) < SUCCESS_XY and np.linalg.norm(b - left) < SUCCESS_XY
        return bool(straight or swapped)

    def success(self, state: SceneState) -> bool:
        """Facts 3.6: both ends within 0.2 m (xy) of opposite groove ends, the rope on the groove floor (let go)."""
        free = all(state.holder(e) is None for e in ENDS)
        return free and self._ends_placed(state) and "groove_bottom" in state.objects["rope"].touching

    def unmet(self, state: SceneState) -> list[str]:
        out = [f"{e} is still held by {state.holder(e)}" for e in ENDS if state.holder(e) is not None]
        if not self._ends_placed(state):
            out.append(f"the rope's ends are not each within {SUCCESS_XY} m of a groove end")
        if "groove_bottom" not in state.objects["rope"].touching:
            out.append("the rope does not lie on the groove's floor")
        return out

    def s_base(self, task: TaskSpec) -> int:
        """One PICK of both ends, one PUT of both."""
        return 2

    def _assignment(self, state: SceneState) -> dict[str, str]:
        """Each robot's end: Alice (at the front) the one nearer the front edge, Bob the other (the Panda's reach
        from the back ends near y 0.25 at the table top)."""
        front, back = (state.objects[e].position for e in ENDS)
        alice_front = front[1] <= back[1]
        return {"Alice": ENDS[0] if alice_front else ENDS[1], "Bob": ENDS[1] if alice_front else ENDS[0]}

    def _carry_z(self, state: SceneState) -> float:
        wall = state.obstacles.get("obstacle_wall")
        if wall is None:
            return CARRY_Z
        return round(float(wall.position[2]) + WALL_HALF[2] + CARRY_OVER_WALL, 3)

    def expert_step(self, state: SceneState) -> Step | None:
        """Both PICK their ends (hovering over the rope at the carry height), then both PUT: the end further
        along -x to the left groove end, each hand travelling CARRY_OVER_WALL above the wall's top. A state
        where only one robot holds an end has no expert step."""
        if self.success(state):
            return None
        carry = self._carry_z(state)
        held = {a.name: state.held.get(a.name) for a in self.agents}
        if all(h is None for h in held.values()):
            ends = self._assignment(state)
            return Step({a: Action("PICK", ends[a], path=even_path(
                tuple(state.ee[a][0]), self.grasp_point(state, a, ends[a]), carry, PATH_POINTS))
                for a in ("Alice", "Bob")})
        if any(h not in ENDS for h in held.values()) or len(set(held.values())) < 2:
            return None
        order = sorted(held, key=lambda a: state.objects[held[a]].position[0])
        goals = dict(zip(order, GROOVE_ENDS, strict=True))
        return Step({a: Action("PUT", held[a], goals[a], even_path(tuple(state.ee[a][0]), self.put_point(goals[a]),
                                                                   carry, PATH_POINTS))
                     for a in ("Alice", "Bob")})

    def measures(self, step: Step) -> dict[str, Measure]:
        """PICK reaches an end; PUT carries it to the phase goal (both robots, one end each)."""
        goals = phase_goals(step)
        out = {}
        for a, act in step.actions.items():
            if act.obj not in ENDS or a not in goals:
                continue
            if act.verb == "PICK":
                out[a] = Measure("PICK", act.obj, True, True)
            elif act.verb == "PUT":
                out[a] = Measure("PUT", act.obj, False, False, (float(goals[a][0]), float(goals[a][1])))
        return out

    def held_after(self, step: Step, held: dict[str, str]) -> dict[str, str]:
        out = dict(held)
        for a, act in step.actions.items():
            if act.verb == "PICK" and act.obj:
                out[a] = act.obj
            elif act.verb == "PUT":
                out.pop(a, None)
        return out

    def idle_action(self, state: SceneState, agent: str) -> Action:
        here = tuple(round(float(v), 3) for v in state.ee[agent][0])
        return Action(WAIT, path=(here,) * self.grammar.path_points)

    def describe(self, state: SceneState) -> str:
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
        lines += gripper_lines(state, tuple(a.name for a in self.agents))
        return "\n".join(lines)

    def parse_description(self, text: str) -> SceneState:
        """Rope ends and grippers back from their coordinates; the rope counts as lying on the table."""
        end_re = re.compile(rf"^(rope_\w+_end|obstacle_wall_\w+_top): {POINT}$")
        identity = np.array([1.0, 0, 0, 0])
        names = tuple(a.name for a in self.agents)
        objects, held, ee = {}, {}, {}
        for line in text.splitlines():
            m = end_re.match(line.strip())
            if m:
                objects[m.group(1)] = ObjectState(np.array([float(m.group(k)) for k in (2, 3, 4)]), identity,
                                                  frozenset({"table"}))
            read_gripper(line, names, ee, held)
        missing = [e for e in ENDS if e not in objects] + [a.name for a in self.agents if a.name not in ee]
        if missing:
            raise ValueError(f"scene description of {self.name} lacks {', '.join(missing)}")
        corners = [objects.pop(f"obstacle_wall_{side}_top", None) for side in ("front", "back")]
        obstacles = {}
        if all(c is not None for c in corners):
            front, back = (c.position for c in corners)
            centre = (front + back) / 2 - np.array([0, 0, 0.25])
            obstacles["obstacle_wall"] = ObjectState(centre, quat_from_yaw(math.atan2(front[0] - back[0],
                                                                                      back[1] - front[1])),
                                                     frozenset())
        mid = (objects[ENDS[0]].position + objects[ENDS[1]].position) / 2
        objects["rope"] = ObjectState(mid, identity, frozenset({"table"}))
        return SceneState(objects, held, ee, obstacles)


def _yaw(quat: np.ndarray) -> float:
    return 2.0 * math.atan2(float(quat[3]), float(quat[0]))

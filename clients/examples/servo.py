"""One robot as its own controller drives it, in a MuJoCo model of its own: the robot's MJCF from sim/robots/
(read as a file, none of the service's twin code), its position servos given a set point every physics step."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import numpy.typing as npt

ROBOTS_DIR = Path(__file__).resolve().parents[2] / "sim" / "robots"
RAIL = "rail"  # sim/robots' naming contract: the prismatic base joint, first of the planning joints
RANGE_MARGIN = 0.05  # [rad or m] beyond the commanded positions, where a cell gives a joint more travel


class NoRobotModel(Exception):
    """No MJCF under sim/robots/ has exactly these planning joints."""


def planning_joints(spec: mujoco.MjSpec) -> list[str]:
    """The joints a trajectory drives: each has a position actuator of its own name (sim/robots' contract)."""
    return [a.name for a in spec.actuators if a.target == a.name]


def find_scene(joints: list[str]) -> tuple[Path, bool]:
    """The scene.xml (robot.xml with its timestep) whose robot has exactly these joints, and whether on its rail.

    UR5e with a gripper or a suction cup share their joints: the first folder in name order is taken (the service
    says no robot model per agent); the two differ only beyond the wrist, a 0.9 kg gripper or a 0.2 kg cup."""
    found = {}
    for scene in sorted(ROBOTS_DIR.glob("*/scene.xml")):
        own = planning_joints(mujoco.MjSpec.from_file(str(scene)))
        found[scene.parent.name] = own
        if joints == own or (own[:1] == [RAIL] and joints == own[1:]):
            return scene, joints[:1] == [RAIL]
    raise NoRobotModel(f"no robot under {ROBOTS_DIR} has the joints {joints}; they have: "
                       + "; ".join(f"{k}: {', '.join(v)}" for k, v in found.items()))


@dataclass
class Servo:
    """A robot's model and state, and the servo lead of velocity feed-forward per planning joint."""

    scene: Path
    model: mujoco.MjModel
    data: mujoco.MjData
    qadr: np.ndarray  # (J,) qpos address of each planning joint
    dofadr: np.ndarray  # (J,) qvel address
    ctrl: np.ndarray  # (J,) actuator ids
    lead: np.ndarray  # (J,) [s]
    prismatic: np.ndarray  # (J,) bool: m and m/s rather than rad and rad/s

    @property
    def q(self) -> np.ndarray:
        return self.data.qpos[self.qadr].copy()

    @property
    def qd(self) -> np.ndarray:
        return self.data.qvel[self.dofadr].copy()

    def step(self, set_point: npt.ArrayLike) -> None:
        self.data.ctrl[self.ctrl] = set_point
        mujoco.mj_step(self.model, self.data)


def load(joints: list[str], q_start: npt.ArrayLike, q_lo: npt.ArrayLike, q_hi: npt.ArrayLike) -> Servo:
    """The robot with these planning joints, standing at `q_start`, its ranges widened to cover [q_lo, q_hi] (a
    cell may give its rail more travel than robot.xml does). Contacts are off: this controller tracks joints; whether
    a path is clear is the validator's question."""
    scene, rail = find_scene(joints)
    spec = mujoco.MjSpec.from_file(str(scene))
    if not rail and RAIL in planning_joints(spec):
        spec.delete(spec.actuator(RAIL))
        spec.delete(spec.joint(RAIL))
    for name, lo, hi in zip(joints, np.asarray(q_lo), np.asarray(q_hi), strict=True):
        joint, act = spec.joint(name), spec.actuator(name)
        joint.range = [min(joint.range[0], lo - RANGE_MARGIN), max(joint.range[1], hi + RANGE_MARGIN)]
        act.ctrlrange = [min(act.ctrlrange[0], lo - RANGE_MARGIN), max(act.ctrlrange[1], hi + RANGE_MARGIN)]
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    model = spec.compile()
    data = mujoco.MjData(model)
    ids = [model.joint(n).id for n in joints]
    ctrl = np.array([model.actuator(n).id for n in joints])
    dofadr = model.jnt_dofadr[ids]
    # A position servo pushes kp (ctrl - q) - kv qd against the joint's damping b qd: with the set point ahead by
    # (kv + b) / kp times the desired velocity, that is kp (q* - q) + (kv + b) (qd* - qd), PD on the trajectory.
    kv = -model.actuator_biasprm[ctrl, 2]
    lead = (kv + model.dof_damping[dofadr]) / model.actuator_gainprm[ctrl, 0]
    servo = Servo(scene, model, data, model.jnt_qposadr[ids], dofadr, ctrl, lead,
                  model.jnt_type[ids] == mujoco.mjtJoint.mjJNT_SLIDE)
    data.qpos[servo.qadr] = q_start
    data.ctrl[ctrl] = q_start
    mujoco.mj_forward(model, data)
    return servo

"""Robot models of the MuJoCo twin: UR5e + two-finger gripper, UR5e + suction cup, Franka Panda + hand, and a
humanoid's upper body with a 7-DoF right arm and a palm.

Each robot lives in its own folder (``<key>/robot.xml``, ``<key>/scene.xml``, ``<key>/README.md``).
``robot.xml`` is a complete MJCF whose worldbody holds only the robot, rooted at a body ``mount`` that
carries the linear ``rail`` joint. A scene builder attaches it with MjSpec, which prefixes every name::

    frame = spec.worldbody.add_frame(pos=mount_pos)
    frame.attach_body(load_spec("panda").body("mount"), "bob/", "")

A cell that bolts a robot to the table asks for it without its rail: ``robot_model(key, rail=False)`` and
``load_spec(key, rail=False)`` give the same arm with the rail joint and its actuator taken out (a fixed base).

Naming contract (before prefixing): ``mount`` (root), ``base`` (DH frame 0), planning joints and their
position actuators (same names, rail first), a site ``flange`` (DH tool flange frame), a body ``tcp``
(weld anchor for grasps) holding the site ``ee`` whose z-axis points back toward the wrist and whose
x-axis is the finger opening direction, and an actuator ``gripper`` (ctrl 0 = open, 1 = closed) for the
robots with fingers. Every body has ``gravcomp="1"``.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
from dataclasses import dataclass
from typing import Literal

import mujoco

__all__ = ["DHTable", "RobotModel", "ROBOTS", "load_spec", "robot_model"]

_HERE = pathlib.Path(__file__).resolve().parent


@dataclass(frozen=True)
class DHTable:
    """A published Denavit-Hartenberg table, one entry per arm joint.

    ``convention == "standard"`` (UR5e): ``T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``; the flange is frame n.
    ``convention == "modified"`` (Panda, Craig): ``T_i = Rx(alpha_i) Tx(a_i) Rz(q_i) Tz(d_i)`` where ``a_i``
    and ``alpha_i`` are the entries listed for joint i (i.e. Craig's a_{i-1}, alpha_{i-1}); the flange is
    frame n translated by ``flange_d`` along its z-axis.
    Poses are relative to the ``base`` body (DH frame 0); joint angles are used without offsets.
    """

    convention: Literal["standard", "modified"]
    a: tuple[float, ...]
    d: tuple[float, ...]
    alpha: tuple[float, ...]
    flange_d: float = 0.0


@dataclass(frozen=True, kw_only=True)
class RobotModel:
    """Static description of one robot model and the names a planner or scene builder needs."""

    key: str
    """Registry key and folder name, e.g. ``"ur5e_gripper"``."""
    xml_path: pathlib.Path
    """Path of ``robot.xml``."""
    joint_names: tuple[str, ...]
    """Planning joints, the rail (if any) first; each has a position actuator of the same name."""
    home: tuple[float, ...]
    """Home configuration, same order as ``joint_names``."""
    tcp_body: str = "tcp"
    """Body that grasp welds attach to."""
    ee_site: str = "ee"
    """Site at the origin of ``tcp_body``: z back toward the wrist, x = finger opening direction."""
    gripper_actuator: str | None
    """Name of the gripper actuator (ctrl 0 = open, 1 = closed), or None for the suction cup."""
    ee_bodies: tuple[str, ...]
    """Bodies of the end effector, whose contacts with each other are allowed."""
    dh: DHTable
    """The published DH table the arm bodies are built from (checked by the tests)."""
    tcp_offset: float
    """Distance of the TCP beyond the tool flange along the approach direction (m)."""
    vmax: tuple[float, ...]
    """Joint velocity limits, same order as ``joint_names`` (rad/s; the rail m/s), from the maker's data sheet."""
    amax: tuple[float, ...]
    """Joint acceleration limits, same order (rad/s^2; the rail m/s^2); see each robot's README for the source."""
    controller_joints: tuple[str, ...]
    """The joint names the robot's own trajectory controller uses (ROS 2 drivers), same order."""
    rail: str | None = "rail"
    """The prismatic base joint along world x, first of ``joint_names``; None for a fixed base."""
    mount_body: str = "mount"
    base_body: str = "base"
    flange_site: str = "flange"

    @property
    def arm_joint_names(self) -> tuple[str, ...]:
        """The arm's revolute joints (``joint_names`` without the rail)."""
        return self.joint_names[1:] if self.rail else self.joint_names

    def without_rail(self) -> RobotModel:
        """The same arm on a fixed base: no rail among the planning joints or in the home pose."""
        if self.rail is None:
            return self
        return dataclasses.replace(self, joint_names=self.joint_names[1:], home=self.home[1:], vmax=self.vmax[1:],
                                   amax=self.amax[1:], controller_joints=self.controller_joints[1:], rail=None)


_PI = math.pi

UR5E_DH = DHTable(
    convention="standard",
    a=(0.0, -0.425, -0.3922, 0.0, 0.0, 0.0),
    d=(0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996),
    alpha=(_PI / 2, 0.0, 0.0, _PI / 2, -_PI / 2, 0.0),
)
"""Universal Robots' published DH parameters of the UR5e."""

PANDA_DH = DHTable(
    convention="modified",
    a=(0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088),
    d=(0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0),
    alpha=(0.0, -_PI / 2, _PI / 2, _PI / 2, -_PI / 2, _PI / 2, _PI / 2),
    flange_d=0.107,
)
"""Franka's documented modified-DH (Craig) parameters of the Panda, with the flange frame F."""

HUMANOID_ARM_DH = DHTable(
    convention="standard",
    a=(0.0,) * 7,
    d=(0.0, 0.0, 0.40, 0.0, 0.40, 0.0, 0.06),
    alpha=(-_PI / 2, _PI / 2, _PI / 2, -_PI / 2, -_PI / 2, _PI / 2, 0.0),
)
"""Our own S-R-S arm (no maker's): spherical shoulder, a 0.40 m upper arm, elbow, a 0.40 m forearm, spherical
wrist, the wrist plate 0.06 m on (see humanoid_arm/README.md for why these lengths)."""

_UR5E_JOINTS = ("rail", "shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")
_UR5E_HOME = (0.0, -_PI / 2, -_PI / 2, _PI / 2, -_PI / 2, -_PI / 2, 0.0)
# The rail is ours (no maker's axis is modelled): 1 m/s and 2 m/s^2, what linear 7th axes for cobots offer.
_RAIL_V, _RAIL_A = 1.0, 2.0
_RAIL_JOINT = "rail_joint"
# UR5e: 180 deg/s on every joint (UR5e data sheet and user manual). UR publishes no acceleration limit (only
# torques); 5 rad/s^2 is what ur_moveit_config gives MoveIt's time parametrisation.
_UR5E_V = (_RAIL_V,) + (_PI,) * 6
_UR5E_A = (_RAIL_A,) + (5.0,) * 6
_UR5E_CONTROLLER = (_RAIL_JOINT, "shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
                    "wrist_2_joint", "wrist_3_joint")

ROBOTS: dict[str, RobotModel] = {
    "ur5e_gripper": RobotModel(
        key="ur5e_gripper",
        xml_path=_HERE / "ur5e_gripper" / "robot.xml",
        joint_names=_UR5E_JOINTS,
        home=_UR5E_HOME,
        gripper_actuator="gripper",
        ee_bodies=("gripper_base", "left_finger", "right_finger", "tcp"),
        dh=UR5E_DH,
        tcp_offset=0.15,
        vmax=_UR5E_V,
        amax=_UR5E_A,
        controller_joints=_UR5E_CONTROLLER,
    ),
    "ur5e_suction": RobotModel(
        key="ur5e_suction",
        xml_path=_HERE / "ur5e_suction" / "robot.xml",
        joint_names=_UR5E_JOINTS,
        home=_UR5E_HOME,
        gripper_actuator=None,
        ee_bodies=("suction_cup", "tcp"),
        dh=UR5E_DH,
        tcp_offset=0.15,
        vmax=_UR5E_V,
        amax=_UR5E_A,
        controller_joints=_UR5E_CONTROLLER,
    ),
    "panda": RobotModel(
        key="panda",
        xml_path=_HERE / "panda" / "robot.xml",
        joint_names=("rail", "joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7"),
        home=(0.0, 0.0, 0.0, 0.0, -_PI / 2, 0.0, _PI / 2, -0.7853),
        gripper_actuator="gripper",
        ee_bodies=("hand", "left_finger", "right_finger", "tcp"),
        dh=PANDA_DH,
        tcp_offset=0.1034,
        # Franka's "Robot and interface specifications" (Panda): q_dot_max and q_ddot_max per joint.
        vmax=(_RAIL_V, 2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61),
        amax=(_RAIL_A, 15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0),
        controller_joints=(_RAIL_JOINT,) + tuple(f"panda_joint{i}" for i in range(1, 8)),
    ),
    "humanoid_arm": RobotModel(
        key="humanoid_arm",
        xml_path=_HERE / "humanoid_arm" / "robot.xml",
        joint_names=("rail", "shoulder_yaw", "shoulder_pitch", "shoulder_roll", "elbow", "forearm_roll",
                     "wrist_pitch", "wrist_roll"),
        # Palm down 0.26 above the mount, 0.60 to its right and 0.32 in front, elbow out (README, "Home pose").
        home=(0.0, -1.2946, -1.5356, 1.6227, -1.885, 1.5533, -1.631, 0.0366),
        gripper_actuator=None,
        ee_bodies=("hand", "tcp"),
        dh=HUMANOID_ARM_DH,
        tcp_offset=0.09,
        # No maker's data sheet: humanlike arm speeds (about 115 deg/s) and accelerations, our choice.
        vmax=(_RAIL_V,) + (2.0,) * 7,
        amax=(_RAIL_A,) + (6.0,) * 7,
        controller_joints=(_RAIL_JOINT,) + tuple(f"right_{j}_joint" for j in (
            "shoulder_yaw", "shoulder_pitch", "shoulder_roll", "elbow", "forearm_roll", "wrist_pitch", "wrist_roll")),
    ),
}
"""All robot models by key."""


def robot_model(key: str, rail: bool = True) -> RobotModel:
    """Robot ``key``, on its rail or (``rail=False``) on a fixed base.

    Raises:
        KeyError: if ``key`` is not a known robot; the message lists the valid keys.
    """
    try:
        robot = ROBOTS[key]
    except KeyError:
        raise KeyError(f"unknown robot {key!r}; valid keys: {', '.join(sorted(ROBOTS))}") from None
    return robot if rail else robot.without_rail()


def load_spec(key: str, rail: bool = True) -> mujoco.MjSpec:
    """Parse ``robot.xml`` of robot ``key`` into a fresh MjSpec (one per call; attach consumes it); with
    ``rail=False`` the rail joint and its actuator are deleted, so the mount is fixed where it is attached.

    Raises:
        KeyError: if ``key`` is not a known robot; the message lists the valid keys.
    """
    robot = robot_model(key)
    spec = mujoco.MjSpec.from_file(str(robot.xml_path))
    if not rail and robot.rail is not None:
        spec.delete(spec.actuator(robot.rail))
        spec.delete(spec.joint(robot.rail))
    return spec

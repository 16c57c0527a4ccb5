"""A plan as robot controllers take it: per step, one trajectory_msgs/JointTrajectory per robot with the joint
names of that robot's own controller, and its grasps and releases as times from the step's start."""

from __future__ import annotations

from service.public import (
    ACCELERATION_TOL,
    GOAL_POSITION_TOL,
    GOAL_TIME_TOLERANCE_S,
    GOAL_VELOCITY_TOL,
    PATH_POSITION_TOL,
    PATH_VELOCITY_TOL,
    DurationPublic,
    GraspTimePublic,
    JointTolerancePublic,
    JointTrajectoryPointPublic,
    JointTrajectoryPublic,
    PlanPublic,
    RobotTrajectoryPublic,
    StepTrajectoriesPublic,
    TrajectoriesPublic,
)


def duration(t: float) -> DurationPublic:
    ns = round(t * 1e9)
    return DurationPublic(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def tolerances(joint_names: list[str], position: float, velocity: float) -> list[JointTolerancePublic]:
    return [JointTolerancePublic(name=n, position=position, velocity=velocity, acceleration=ACCELERATION_TOL)
            for n in joint_names]


def joint_trajectories(task_id: str, plan: PlanPublic,
                       controller_joints: dict[str, dict[str, str]]) -> TrajectoriesPublic:
    """`controller_joints`: per robot, each of its joints as the plan names it -> as its controller names it."""
    steps = []
    for n, step in enumerate(plan.steps):
        traj = step.trajectory
        if traj is None:
            continue
        robots = []
        for robot, names in controller_joints.items():
            cols = [traj.joint_names.index(j) for j in names if j in traj.joint_names]
            points = [JointTrajectoryPointPublic(
                positions=[p.q[c] for c in cols], velocities=[p.qd[c] for c in cols] if p.qd else [],
                accelerations=[p.qdd[c] for c in cols] if p.qdd else [], time_from_start=duration(p.t))
                for p in traj.points]
            events = [GraspTimePublic(time_from_start=duration(traj.points[e.index].t), obj=e.obj, grasp=e.grasp)
                      for e in traj.events if e.agent == robot]
            joints = [names[traj.joint_names[c]] for c in cols]
            robots.append(RobotTrajectoryPublic(
                robot=robot, action=step.actions.get(robot, "WAIT"),
                joint_trajectory=JointTrajectoryPublic(joint_names=joints, points=points), grasp_events=events,
                path_tolerance=tolerances(joints, PATH_POSITION_TOL, PATH_VELOCITY_TOL),
                goal_tolerance=tolerances(joints, GOAL_POSITION_TOL, GOAL_VELOCITY_TOL),
                goal_time_tolerance=duration(GOAL_TIME_TOLERANCE_S)))
        steps.append(StepTrajectoriesPublic(step=n, duration_s=traj.points[-1].t, robots=robots))
    return TrajectoriesPublic(task_id=task_id, format="joint_trajectory", steps=steps)

"""Tests of the robot models in sim/robots: kinematics, stability, self-contacts and attachment."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim.robots import ROBOTS, DHTable, RobotModel, load_spec

KEYS = sorted(ROBOTS)
_G = mujoco.mjtGeom
PRIMITIVES = {int(_G.mjGEOM_CAPSULE), int(_G.mjGEOM_CYLINDER), int(_G.mjGEOM_BOX), int(_G.mjGEOM_SPHERE)}


# ---------------------------------------------------------------------------------------------- helpers


def _rot_x(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    m = np.eye(4)
    m[1:3, 1:3] = [[c, -s], [s, c]]
    return m


def _rot_z(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    m = np.eye(4)
    m[0:2, 0:2] = [[c, -s], [s, c]]
    return m


def _trans(x: float, y: float, z: float) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = [x, y, z]
    return m


def dh_flange(dh: DHTable, q: np.ndarray) -> np.ndarray:
    """Flange pose in DH frame 0 as the product of the published DH transforms."""
    t = np.eye(4)
    for qi, a, d, alpha in zip(q, dh.a, dh.d, dh.alpha, strict=True):
        if dh.convention == "standard":
            t = t @ _rot_z(qi) @ _trans(0, 0, d) @ _trans(a, 0, 0) @ _rot_x(alpha)
        else:
            t = t @ _rot_x(alpha) @ _trans(a, 0, 0) @ _rot_z(qi) @ _trans(0, 0, d)
    return t @ _trans(0, 0, dh.flange_d)


def _model(robot: RobotModel, scene: bool = False) -> mujoco.MjModel:
    path = robot.xml_path.with_name("scene.xml") if scene else robot.xml_path
    return mujoco.MjModel.from_xml_path(str(path))


def _qpos_adr(model: mujoco.MjModel, names: tuple[str, ...]) -> np.ndarray:
    return np.array([model.jnt_qposadr[model.joint(n).id] for n in names])


def _set_home(robot: RobotModel, model: mujoco.MjModel, data: mujoco.MjData) -> None:
    data.qpos[_qpos_adr(model, robot.joint_names)] = robot.home
    for name, q in zip(robot.joint_names, robot.home, strict=True):
        data.ctrl[model.actuator(name).id] = q
    if robot.gripper_actuator is not None:
        data.ctrl[model.actuator(robot.gripper_actuator).id] = 0.0  # open
    mujoco.mj_forward(model, data)


def _pose_in(data: mujoco.MjData, body_id: int, pos: np.ndarray, mat: np.ndarray) -> np.ndarray:
    """A world pose (pos, 3x3 mat) expressed in the frame of body ``body_id``."""
    rb = data.xmat[body_id].reshape(3, 3)
    t = np.eye(4)
    t[:3, :3] = rb.T @ mat.reshape(3, 3)
    t[:3, 3] = rb.T @ (pos - data.xpos[body_id])
    return t


# ------------------------------------------------------------------------------------------------ tests


def test_load_spec_unknown_key_lists_valid_keys() -> None:
    with pytest.raises(KeyError, match="ur5e_gripper"):
        load_spec("ur10")
    assert isinstance(load_spec("panda"), mujoco.MjSpec)


@pytest.mark.parametrize("key", KEYS)
def test_flange_matches_published_dh(key: str) -> None:
    """MuJoCo FK of the flange site relative to the base body equals the DH product (50 random q)."""
    robot = ROBOTS[key]
    model = _model(robot)
    data = mujoco.MjData(model)
    arm = robot.arm_joint_names
    adr = _qpos_adr(model, arm)
    ranges = np.array([model.jnt_range[model.joint(n).id] for n in arm])
    base = model.body(robot.base_body).id
    site = model.site(robot.flange_site).id
    rng = np.random.default_rng(1234)
    for _ in range(50):
        q = rng.uniform(ranges[:, 0], ranges[:, 1])
        data.qpos[:] = model.qpos0
        data.qpos[model.jnt_qposadr[model.joint("rail").id]] = rng.uniform(*model.jnt_range[0])
        data.qpos[adr] = q
        mujoco.mj_kinematics(model, data)
        got = _pose_in(data, base, data.site_xpos[site], data.site_xmat[site])
        want = dh_flange(robot.dh, q)
        np.testing.assert_allclose(got[:3, 3], want[:3, 3], atol=1e-6, rtol=0)
        np.testing.assert_allclose(got[:3, :3], want[:3, :3], atol=1e-6, rtol=0)


@pytest.mark.parametrize("key", KEYS)
def test_naming_contract(key: str) -> None:
    robot = ROBOTS[key]
    model = _model(robot)
    assert model.body(1).name == robot.mount_body == "mount"
    np.testing.assert_allclose(model.body_pos[1], 0.0)
    np.testing.assert_allclose(model.body_quat[1], [1, 0, 0, 0])
    rail = model.joint("rail")
    assert rail.id == 0 and rail.type[0] == mujoco.mjtJoint.mjJNT_SLIDE
    np.testing.assert_allclose(rail.axis, [1, 0, 0])
    for name in robot.joint_names:  # a position actuator per planning joint, ctrlrange = joint range
        act = model.actuator(name)
        assert act.trntype[0] == mujoco.mjtTrn.mjTRN_JOINT and model.joint(act.trnid[0]).name == name
        if name != "rail":
            np.testing.assert_allclose(act.ctrlrange, model.joint(name).range)
    actuators = {model.actuator(i).name for i in range(model.nu)}
    if robot.gripper_actuator:
        assert robot.gripper_actuator == "gripper"
        np.testing.assert_allclose(model.actuator("gripper").ctrlrange, [0, 1])
    else:
        assert "gripper" not in actuators
    assert model.nu == len(robot.joint_names) + (robot.gripper_actuator is not None)
    for body in robot.ee_bodies + (robot.tcp_body, robot.base_body):
        assert model.body(body).id > 0
    assert model.site(robot.ee_site).bodyid[0] == model.body(robot.tcp_body).id
    np.testing.assert_allclose(model.site(robot.ee_site).pos, 0.0)
    np.testing.assert_array_equal(model.body_gravcomp[1:], 1.0)
    for g in range(model.ngeom):  # primitives only; the pedestal is the only non-colliding geom
        assert int(model.geom_type[g]) in PRIMITIVES
        colliding = model.geom_contype[g] == 1 and model.geom_conaffinity[g] == 1
        assert colliding != (model.geom_bodyid[g] == model.body("mount").id)


@pytest.mark.parametrize("key", KEYS)
def test_home_ee_pose(key: str) -> None:
    """At home the ee site is beside and above the mount (in front for the arms, to the right of the humanoid,
    which faces -y), its z-axis pointing up (tool down)."""
    robot = ROBOTS[key]
    model = _model(robot, scene=True)
    data = mujoco.MjData(model)
    _set_home(robot, model, data)
    ee = data.site(robot.ee_site)
    offset = ee.xpos - data.body(robot.mount_body).xpos
    expected = {
        "ur5e_gripper": (0.492, 0.133, 0.338),
        "ur5e_suction": (0.492, 0.133, 0.338),
        "panda": (0.5545, 0.0, 0.521),
        "humanoid_arm": (-0.60, -0.32, 0.26),
    }[key]
    np.testing.assert_allclose(offset, expected, atol=2e-3)
    # z up (tool pointing down); x = finger opening direction along world x (UR5e: -x, Panda: +x).
    x_sign = 1.0 if key == "panda" else -1.0
    np.testing.assert_allclose(ee.xmat.reshape(3, 3), np.diag([x_sign, x_sign, 1.0]), atol=1e-3)
    # TCP distance beyond the flange along the tool axis.
    flange = data.site(robot.flange_site)
    rel = flange.xmat.reshape(3, 3).T @ (ee.xpos - flange.xpos)
    np.testing.assert_allclose(rel, [0, 0, robot.tcp_offset], atol=1e-6)


@pytest.mark.parametrize("key", [k for k in KEYS if ROBOTS[k].gripper_actuator])
def test_fingers_do_not_reach_far_beyond_tcp(key: str) -> None:
    """No finger geom reaches more than 0.02 m beyond the ee site along the approach direction."""
    robot = ROBOTS[key]
    model = _model(robot)
    data = mujoco.MjData(model)
    for closing in (0.0, 1.0):
        _set_home(robot, model, data)
        for jname in ("left_finger", "right_finger"):
            lo, hi = model.jnt_range[model.joint(jname).id]
            data.qpos[model.jnt_qposadr[model.joint(jname).id]] = lo + closing * (hi - lo)
        mujoco.mj_forward(model, data)
        ee = data.site(robot.ee_site)
        approach = -ee.xmat.reshape(3, 3)[:, 2]
        fingers = [model.body(n).id for n in ("left_finger", "right_finger")]
        for g in np.flatnonzero(np.isin(model.geom_bodyid, fingers)):
            assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
            corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
            pts = data.geom_xpos[g] + (corners * model.geom_size[g]) @ data.geom_xmat[g].reshape(3, 3).T
            assert ((pts - ee.xpos) @ approach).max() <= 0.02 + 1e-9


@pytest.mark.parametrize("key", KEYS)
def test_holds_home_without_warnings(key: str) -> None:
    """1 s at home with seeded ctrl noise (none in the last 0.4 s): no warnings, no NaN, within 0.02."""
    robot = ROBOTS[key]
    model = _model(robot, scene=True)
    assert model.opt.timestep == 0.002
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    data = mujoco.MjData(model)
    _set_home(robot, model, data)
    act = np.array([model.actuator(n).id for n in robot.joint_names])
    home = np.asarray(robot.home)
    rng = np.random.default_rng(7)
    for step in range(500):
        noise = rng.normal(0.0, 0.01, home.size) if step < 300 else 0.0
        data.ctrl[act] = home + noise
        mujoco.mj_step(model, data)
    for name, w in mujoco.mjtWarning.__members__.items():
        if name != "mjNWARNING":
            assert data.warning[int(w)].number == 0, name
    assert np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()
    q = data.qpos[_qpos_adr(model, robot.joint_names)]
    assert np.abs(q - home).max() < 0.02


@pytest.mark.parametrize("key", KEYS)
def test_tracks_slow_ramp_without_oscillation(key: str) -> None:
    """A 0.4 rad ramp on every arm joint over 2 s is tracked closely and settles without ringing.

    The rail (kp 20000 against damping 1500) lags a ramp by about 0.075 s of its travel.
    """
    robot = ROBOTS[key]
    model = _model(robot, scene=True)
    data = mujoco.MjData(model)
    _set_home(robot, model, data)
    act = np.array([model.actuator(n).id for n in robot.joint_names])
    adr = _qpos_adr(model, robot.joint_names)
    home = np.asarray(robot.home)
    delta = np.full(home.size, 0.4)  # joint4 of the Panda stays inside [-2.4, -0.0698]
    rail_lo, rail_hi = model.jnt_range[model.joint("rail").id]
    delta[0] = 0.2 if home[0] + 0.2 <= rail_hi else -0.2  # rail, metres, toward the inside of its range
    max_arm_err = max_rail_err = 0.0
    for step in range(2500):
        target = home + delta * min(step / 1000, 1.0)
        data.ctrl[act] = target
        if robot.gripper_actuator:
            data.ctrl[model.actuator(robot.gripper_actuator).id] = np.clip((step - 500) / 500, 0.0, 1.0)
            if step == 499:
                _assert_fingers_at(model, data, robot, ctrl=0.0)
        mujoco.mj_step(model, data)
        err = np.abs(data.qpos[adr] - target)
        max_arm_err = max(max_arm_err, float(err[1:].max()))
        max_rail_err = max(max_rail_err, float(err[0]))
    assert max_arm_err < 0.02
    assert max_rail_err < 0.02
    final = np.abs(data.qpos[adr] - target)
    assert final[1:].max() < 2e-3 and final[0] < 0.01
    assert np.abs(data.qvel).max() < 1e-2
    assert data.ncon == 0
    if robot.gripper_actuator:
        _assert_fingers_at(model, data, robot, ctrl=1.0)


def _assert_fingers_at(model: mujoco.MjModel, data: mujoco.MjData, robot: RobotModel, ctrl: float) -> None:
    """Both coupled fingers sit where the gripper servo puts them for ``ctrl`` (0 open, 1 closed)."""
    act = model.actuator(robot.gripper_actuator)
    gain, bias = act.gainprm[0], act.biasprm[:2]
    target = (gain * ctrl + bias[0]) / -bias[1]
    q = data.qpos[_qpos_adr(model, ("left_finger", "right_finger"))]
    np.testing.assert_allclose(q, [target, target], atol=1e-3)
    lo, hi = model.jnt_range[model.joint("left_finger").id]
    # UR5e finger joints measure closing travel (open = lo); Panda finger joints measure opening (open = hi).
    open_q, closed_q = (lo, hi) if robot.key.startswith("ur5e") else (hi, lo)
    assert target == pytest.approx(open_q if ctrl == 0.0 else closed_q)


@pytest.mark.parametrize("key", KEYS)
def test_no_self_contact_at_home(key: str) -> None:
    robot = ROBOTS[key]
    model = _model(robot, scene=True)
    data = mujoco.MjData(model)
    _set_home(robot, model, data)
    assert data.ncon == 0, [
        (model.body(model.geom_bodyid[c.geom1]).name, model.body(model.geom_bodyid[c.geom2]).name)
        for c in data.contact[: data.ncon]
    ]
    assert model.geom("floor").pos[2] == -0.5


def _attach(spec: mujoco.MjSpec, key: str, prefix: str, x: float) -> None:
    frame = spec.worldbody.add_frame(pos=[x, 0.0, 0.0])
    frame.attach_body(load_spec(key).body("mount"), prefix, "")


@pytest.mark.parametrize("key", KEYS)
def test_two_instances_attach(key: str) -> None:
    robot = ROBOTS[key]
    spec = mujoco.MjSpec()
    _attach(spec, key, "a/", 0.0)
    _attach(spec, key, "b/", 1.5)
    model = spec.compile()
    data = mujoco.MjData(model)
    for p in ("a/", "b/"):
        for name in robot.joint_names:
            assert model.joint(p + name).id >= 0
            assert model.actuator(p + name).id >= 0
        assert model.site(p + robot.ee_site).id >= 0
        assert model.site(p + robot.flange_site).id >= 0
        assert model.body(p + robot.tcp_body).id >= 0
        assert model.body(p + robot.mount_body).id >= 0
        for b in robot.ee_bodies:
            assert model.body(p + b).id >= 0
        if robot.gripper_actuator:
            assert model.actuator(p + robot.gripper_actuator).id >= 0
            assert model.equality(p + "finger_coupling").id >= 0
        # Joint ranges survive the attachment (radians, not re-interpreted as degrees).
        np.testing.assert_allclose(
            model.joint(p + robot.joint_names[2]).range, _model(robot).joint(robot.joint_names[2]).range
        )
        data.qpos[_qpos_adr(model, tuple(p + n for n in robot.joint_names))] = robot.home
    mujoco.mj_forward(model, data)
    gap = data.site("b/" + robot.ee_site).xpos - data.site("a/" + robot.ee_site).xpos
    np.testing.assert_allclose(gap, [1.5, 0, 0], atol=1e-9)
    assert data.ncon == 0
    assert model.nexclude == (2 if robot.gripper_actuator else 0)


def test_all_robots_in_one_spec() -> None:
    """The three models share no default-class or asset names, so they coexist in one scene."""
    spec = mujoco.MjSpec()
    for i, key in enumerate(KEYS):
        _attach(spec, key, f"r{i}/", 1.5 * i)
    model = spec.compile()
    assert model.nu == sum(len(r.joint_names) + (r.gripper_actuator is not None) for r in ROBOTS.values())

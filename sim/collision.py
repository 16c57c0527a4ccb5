"""Collision checking of robot configurations, with explicit allowed contacts and reasons that name bodies.

It runs on its own copy of the model whose robot geoms carry a planning margin, so physics is untouched;
a contact counts when its distance is below `threshold` (the margin while planning, 0 for the dense re-check).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from functools import cached_property

import mujoco
import numpy as np

from sim.geometry import compose, relative_pose
from sim.handles import BodyKind, ObjectHandle
from sim.twin import Twin

PLAN_MARGIN = 0.01  # [m] clearance the planner keeps from everything it may not touch
# Contact classes of the checker's geoms (contype bits; conaffinity: the classes a geom meets)
_ROBOT, _SUPPORT, _FIXED, _RESTING, _CARRIED = 1, 2, 4, 8, 16
_ALL = 31
REST_DEPTH = 0.001  # [m] a carried object may sit this deep in a support (resting on it as it is lifted or set),
# or in an object it rested against when it was grasped (as it leaves it)


@dataclass(frozen=True)
class Held:
    """An object carried by an agent's tcp: its pose in the tcp frame (kept rigidly by a free object; a hinged
    one turns on its hinge to keep the grasp point nearest the tcp)."""

    obj: str
    p_tcp_obj: np.ndarray
    q_tcp_obj: np.ndarray
    against: frozenset[str] = frozenset()  # objects it rested against when grasped: it may leave them touching

    @cached_property
    def p_obj_tcp(self) -> np.ndarray:
        """The grasp point: the tcp's position in the object's frame (asked at every configuration checked)."""
        return relative_pose(self.p_tcp_obj, self.q_tcp_obj, np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]))[0]


def hinge_angle(model: mujoco.MjModel, data: mujoco.MjData, h: ObjectHandle, p_obj_grasp: np.ndarray,
                p_world_tcp: np.ndarray) -> float:
    """The angle [rad] of a hinged body (its kinematics computed at its present angle) that brings its grasp
    point `p_obj_grasp` (body frame) nearest to `p_world_tcp`, within the joint's range."""
    jnt = int(model.body_jntadr[h.body])
    anchor, axis = data.xanchor[jnt], data.xaxis[jnt]
    grasp = data.xpos[h.body] + data.xmat[h.body].reshape(3, 3) @ p_obj_grasp
    u, v = grasp - anchor, p_world_tcp - anchor
    u, v = u - axis * (axis @ u), v - axis * (axis @ v)
    cross = np.array([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]])
    turn = float(np.arctan2(axis @ cross, u @ v))  # np.cross's own arithmetic, without its axis handling
    angle = float(data.qpos[h.qadr]) + turn
    if model.jnt_limited[jnt]:
        lo, hi = model.jnt_range[jnt]
        angle = min(max(angle, float(lo)), float(hi))  # np.clip's value, without its cost on a scalar
    return angle


class CollisionChecker:
    """Sets all robots to a configuration (carrying held objects) and reports the disallowed contacts."""

    def __init__(self, twin: Twin, margin: float = PLAN_MARGIN) -> None:
        self.twin = twin
        self.margin = margin
        self.model = copy.copy(twin.model)
        self.data = mujoco.MjData(self.model)
        m = self.model
        names: list[str] = []
        index: dict[tuple[str, str], int] = {}

        def entity(key: tuple[str, str], display: str) -> int:
            if key not in index:
                index[key] = len(names)
                names.append(display)
            return index[key]

        self.arm_entity = {a: entity(("arm", a), a) for a in twin.robots}
        self.ee_entity = {a: entity(("ee", a), a) for a in twin.robots}
        self.object_entity = {o: entity(("obj", o), o) for o in twin.objects}
        geom_entity = np.empty(m.ngeom, dtype=int)
        robot_geoms = []
        for g in range(m.ngeom):
            b = int(m.geom_bodyid[g])
            for a, r in twin.robots.items():
                if b in r.bodies:
                    geom_entity[g] = self.ee_entity[a] if b in r.ee_bodies else self.arm_entity[a]
                    robot_geoms.append(g)
                    break
            else:
                name = twin.entity_name(b)
                geom_entity[g] = (self.object_entity[name] if name in self.object_entity
                                  else entity(("fixed", name), name))
        self.geom_entity = geom_entity
        self.names = names
        m.geom_margin[robot_geoms] = margin
        self._object_geoms = {o: np.flatnonzero(geom_entity == e) for o, e in self.object_entity.items()}
        self._carried: frozenset[str] = frozenset()
        self._carry_key: frozenset[tuple[str, frozenset[str]]] = frozenset()
        n = len(names)
        base = np.zeros((n, n), dtype=bool)
        fixed = [i for (kind, _), i in index.items() if kind == "fixed"]
        base[np.ix_(fixed, fixed)] = True
        for a in twin.robots:
            base[self.ee_entity[a], self.ee_entity[a]] = True
        objs = list(self.object_entity.values())
        supports = [index[("fixed", s)] for s in twin.family.support_bodies if ("fixed", s) in index]
        base[np.ix_(objs, supports)] = True
        base[np.ix_(supports, objs)] = True
        if twin.family.objects_may_touch:
            base[np.ix_(objs, objs)] = True
        robots = list(self.arm_entity.values()) + list(self.ee_entity.values())
        touchable = [self.object_entity[o] for o in twin.family.touchable]
        base[np.ix_(robots, touchable)] = True
        base[np.ix_(touchable, robots)] = True
        self.base_allowed = base
        # Clearance [m] the hands keep from some bodies: each (hand geom, body geom) pair is measured with
        # mj_geomDistance, as contacts within a margin are not reported reliably for meshes.
        self._clearance_pairs: list[tuple[int, int, float, int, int]] = []
        for name, clearance in twin.family.hand_clearance.items():
            if ("fixed", name) not in index:
                continue
            e = index[("fixed", name)]
            for a, r in twin.robots.items():
                hand = [g for g in range(m.ngeom) if int(m.geom_bodyid[g]) in r.ee_bodies
                        and (m.geom_contype[g] or m.geom_conaffinity[g])]
                self._clearance_pairs += [(g, int(w), clearance - margin, self.ee_entity[a], e)
                                          for g in hand for w in np.flatnonzero(geom_entity == e)]
        self._supports = np.array(supports, dtype=int)
        self._set_contact_classes(robot_geoms, supports)
        self._is_support = np.zeros(n, dtype=bool)
        self._is_support[self._supports] = True
        # What the held objects are (per entity) and what each may touch: masks, as np.isin costs more per
        # check than MuJoCo's collision pass itself.
        self._is_carried = np.zeros(n, dtype=bool)
        self._may_touch = np.zeros((n, n), dtype=bool)
        self.held: dict[str, Held] = {}

    def _set_contact_classes(self, robot_geoms: list[int], supports: list[int]) -> None:
        """Contact bits of the checker's own model, so that MuJoCo computes no contact the rules always allow:
        fixed bodies among themselves, an object at rest on a support (or on another object, where objects may
        touch). Robots and carried objects meet everything; an object at rest meets robots, carried objects and
        fixed bodies that are not supports."""
        m = self.model
        solid = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
        rest = _ROBOT | _FIXED | _CARRIED | (0 if self.twin.family.objects_may_touch else _RESTING)
        meets = {_ROBOT: _ALL, _SUPPORT: _ROBOT | _CARRIED, _FIXED: _ROBOT | _RESTING | _CARRIED, _RESTING: rest}
        is_object = np.isin(self.geom_entity, list(self.object_entity.values()))
        kind = np.where(is_object, _RESTING, np.where(np.isin(self.geom_entity, supports), _SUPPORT, _FIXED))
        kind[robot_geoms] = _ROBOT
        for g in np.flatnonzero(solid):
            m.geom_contype[g], m.geom_conaffinity[g] = int(kind[g]), meets[int(kind[g])]
        self._resting_affinity = rest
        # A body's bits are its geoms' together: MuJoCo culls body pairs by them before it looks at a geom. A
        # body is one entity's, so an object's bodies take its class whole.
        m.body_contype[:] = m.body_conaffinity[:] = 0
        np.bitwise_or.at(m.body_contype, m.geom_bodyid, m.geom_contype)
        np.bitwise_or.at(m.body_conaffinity, m.geom_bodyid, m.geom_conaffinity)
        self._solid_of = {o: g[solid[g]] for o, g in self._object_geoms.items()}
        self._bodies_of = {o: np.unique(m.geom_bodyid[g]) for o, g in self._solid_of.items()}

    def _mark(self, obj: str, carried: bool) -> None:
        """An object's contact class: carried (meets everything, with the robots' clearance) or at rest."""
        m, g, b = self.model, self._solid_of[obj], self._bodies_of[obj]
        m.geom_margin[g] = self.margin if carried else 0.0
        m.geom_contype[g] = m.body_contype[b] = _CARRIED if carried else _RESTING
        m.geom_conaffinity[g] = m.body_conaffinity[b] = _ALL if carried else self._resting_affinity

    def sync(self) -> None:
        """Take the physics state (object poses, held objects) as the starting point for checks."""
        d, td = self.data, self.twin.data
        d.qpos[:] = td.qpos
        d.mocap_pos[:] = td.mocap_pos
        d.mocap_quat[:] = td.mocap_quat
        mujoco.mj_kinematics(self.model, d)
        self.held = {}
        for agent, obj in self.twin.held.items():
            if obj is not None:
                self.held[agent] = self.hold(agent, obj)

    def hold(self, agent: str, obj: str) -> Held:
        """The grasp of `obj` by `agent` as the checker's current configuration has them."""
        d = self.data
        tcp, body = self.twin.robots[agent].tcp_body, self.twin.objects[obj].body
        p, q = relative_pose(d.xpos[tcp], d.xquat[tcp], d.xpos[body], d.xquat[body])
        return Held(obj, p, q, self._touching(obj))

    def _touching(self, obj: str) -> frozenset[str]:
        """The objects `obj` touches in the current configuration."""
        d = self.data
        self._mark(obj, True)  # at rest it would not meet the objects it touches
        mujoco.mj_collision(self.model, d)
        self._mark(obj, obj in self._carried)
        e = self.geom_entity[d.contact.geom[:d.ncon]][d.contact.dist[:d.ncon] < 0]
        me = self.object_entity[obj]
        others = set(e[e[:, 0] == me, 1]) | set(e[e[:, 1] == me, 0])
        return frozenset(o for o, i in self.object_entity.items() if i in others)

    def allowed(self, held: dict[str, Held] | None = None,
                grasping: dict[str, set[str]] | None = None) -> np.ndarray:
        """The allowed-contact matrix of a phase: base rules plus each agent with what it holds or grasps."""
        allowed = self.base_allowed.copy()
        held = self.held if held is None else held
        entities = list(self.object_entity.values())
        for h in held.values():
            # Objects at rest may touch, and lie on their supports; a carried one may not sweep through either
            # (it may only rest on a support, see _bad).
            e = self.object_entity[h.obj]
            allowed[e, entities] = allowed[entities, e] = False
            allowed[e, self._supports] = allowed[self._supports, e] = False
        for h in held.values():
            for o in self.twin.family.tool_contacts.get(h.obj, ()):
                e, other = self.object_entity[h.obj], self.object_entity[o]
                allowed[e, other] = allowed[other, e] = True
        pairs = {a: {h.obj} for a, h in held.items()}
        for a, objs in (grasping or {}).items():
            pairs.setdefault(a, set()).update(objs)
        for a, objs in pairs.items():
            for o in objs:
                for e in (self.arm_entity[a], self.ee_entity[a]):
                    allowed[e, self.object_entity[o]] = allowed[self.object_entity[o], e] = True
        return allowed

    def _carry(self, held: dict[str, Held]) -> None:
        """Carried objects keep the robots' clearance (physics lets a held object lag and swing a little), and
        may touch what each rested against when it was grasped (see _bad)."""
        key = frozenset((h.obj, h.against) for h in held.values())
        if key == self._carry_key:
            return
        self._carry_key = key
        objs = frozenset(h.obj for h in held.values())
        for o in self._carried - objs:
            self._mark(o, False)
        for o in objs - self._carried:
            self._mark(o, True)
        self._carried = objs
        self._is_carried[:] = False
        self._is_carried[[self.object_entity[o] for o in objs]] = True
        self._may_touch[:] = self._is_carried[:, None] & self._is_support[None, :]
        for h in held.values():
            for o in h.against:
                self._may_touch[self.object_entity[h.obj], self.object_entity[o]] = True
        self._may_touch |= self._may_touch.T

    def set_configuration(self, q: np.ndarray, held: dict[str, Held] | None = None) -> None:
        m, d = self.model, self.data
        d.qpos[self.twin.qadr] = q
        mujoco.mj_kinematics(m, d)
        held = self.held if held is None else held
        self._carry(held)
        if held:
            carried: set[str] = set()  # an object two robots hold goes with the first
            for agent, h in held.items():
                oh = self.twin.objects[h.obj]
                if h.obj in carried or oh.kind is BodyKind.LINK:
                    continue
                carried.add(h.obj)
                tcp = self.twin.robots[agent].tcp_body
                if oh.kind is BodyKind.HINGE:
                    d.qpos[oh.qadr] = hinge_angle(m, d, oh, h.p_obj_tcp, d.xpos[tcp])
                    continue
                p, quat = compose(d.xpos[tcp], d.xquat[tcp], h.p_tcp_obj, h.q_tcp_obj)
                d.qpos[oh.qadr:oh.qadr + 3] = p
                d.qpos[oh.qadr + 3:oh.qadr + 7] = quat
            mujoco.mj_kinematics(m, d)

    def _too_near(self, allowed: np.ndarray, threshold: float) -> list[tuple[int, int]]:
        """Hand-body pairs nearer than their clearance (less the planning margin) plus `threshold`."""
        out = []
        for g_hand, g_body, extra, e_hand, e_body in self._clearance_pairs:
            if allowed[e_hand, e_body]:
                continue
            limit = threshold + extra
            if mujoco.mj_geomDistance(self.model, self.data, g_hand, g_body, limit, None) < limit:
                out.append((e_hand, e_body))
        return out

    def _bad(self, allowed: np.ndarray, threshold: float) -> np.ndarray:
        near = self._too_near(allowed, threshold) if self._clearance_pairs else []
        pairs = self._contacts(allowed, threshold)
        return np.concatenate([pairs, np.array(near, dtype=int).reshape(-1, 2)]) if near else pairs

    def _contacts(self, allowed: np.ndarray, threshold: float) -> np.ndarray:
        d = self.data
        mujoco.mj_collision(self.model, d)
        n = d.ncon
        if n == 0:
            return np.zeros((0, 2), dtype=int)
        geom = d.contact.geom[:n]
        dist = d.contact.dist[:n]
        e = self.geom_entity[geom]
        bad = ~allowed[e[:, 0], e[:, 1]] & (dist < threshold)
        if self._carried:
            bad &= ~self._may_touch[e[:, 0], e[:, 1]] | (dist < -REST_DEPTH)
        return e[bad]

    def is_free(self, q: np.ndarray, allowed: np.ndarray, threshold: float | None = None,
                held: dict[str, Held] | None = None) -> bool:
        self.set_configuration(q, held)
        return len(self._bad(allowed, self.margin if threshold is None else threshold)) == 0

    def collisions(self, q: np.ndarray, allowed: np.ndarray, threshold: float = 0.0,
                   held: dict[str, Held] | None = None) -> list[tuple[str, str]]:
        """The disallowed contacts at `q` as sorted (name, name) pairs, e.g. ("Alice", "Bob"), ("Bob", "table")."""
        self.set_configuration(q, held)
        pairs = {tuple(sorted((self.names[a], self.names[b]))) for a, b in self._bad(allowed, threshold)}
        return sorted(pairs)

    def park(self, obj: str) -> None:
        """Move an object out of the cell (far beyond its walls), e.g. one a replayed plan has packed away."""
        index = list(self.twin.objects).index(obj)
        self.place(obj, np.array([20.0 + index, 20.0, 2.0]), np.array([1.0, 0.0, 0.0, 0.0]))

    def place(self, obj: str, p_world: np.ndarray, q_world: np.ndarray) -> None:
        """Move a (released) free object in the checker's world, e.g. where a planned place leaves it; a hinged
        body or a cable's end stays where it is."""
        oh = self.twin.objects[obj]
        if oh.kind is not BodyKind.FREE:
            return
        self.data.qpos[oh.qadr:oh.qadr + 3] = p_world
        self.data.qpos[oh.qadr + 3:oh.qadr + 7] = q_world

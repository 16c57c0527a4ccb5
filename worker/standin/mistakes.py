"""The stand-in's mistakes: a correct step turned into one that validation rejects, of the kinds LLM
planners make (facts 9): a colliding or unreachable PATH, a wrong or unreachable target, a missing robot; and
valid steps that cost a step (poor) or leave the task worse off (silent), which validation lets through.
A library of makers by kind; a family's StandinProfile names the ones it uses and gives the data they need."""

from __future__ import annotations

import random
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace

import numpy as np

from sim.errors import UnknownName
from sim.families.family import Family
from sim.plan import WAIT, Action, Point, Step
from sim.state import SceneState

TOO_HIGH_Z = 1.15
CLEARANCE = 0.12  # [m] a misplaced object is put down at least this far (in x, y) from every other object


@dataclass(frozen=True)
class Mistake:
    kind: str
    step: Step
    omit: str | None = None  # the robot whose plan line the answer leaves out


Maker = Callable[[Family, SceneState, Step, random.Random], Mistake | None]
Free = Callable[[Family, SceneState, Step, str, Action], bool]  # whether an action's place is free for it


def _acting(step: Step, pred: Callable[[Action], bool] = lambda a: True) -> list[str]:
    return [agent for agent, act in step.actions.items() if act.verb != WAIT and pred(act)]


def _with(step: Step, **actions: Action) -> Step:
    return Step({**step.actions, **actions})


def _obj(act: Action) -> str:
    """The object of an action picked for the object it names (a KeyError, as indexing by its None would be)."""
    if act.obj is None:
        raise KeyError(None)
    return act.obj


def _path(act: Action) -> tuple[Point, ...]:
    """The PATH of an action picked for having one (a TypeError, as taking the length of its None would be)."""
    if act.path is None:
        raise TypeError(f"{act.verb} has no PATH")
    return act.path


def _point(p: np.ndarray) -> Point:
    x, y, z = (float(v) for v in p)
    return x, y, z


def missing_line(family: Family, state: SceneState, step: Step, rng: random.Random) -> Mistake:
    return Mistake("missing_line", step, rng.choice(list(step.actions)))


def wrong_target(family: Family, state: SceneState, step: Step, rng: random.Random) -> Mistake | None:
    """An object given a target the family says is wrong for it (Sort: a cube onto another cube's plate)."""
    wrong = family.standin.wrong_targets
    agents = _acting(step, lambda a: a.obj is not None and bool(wrong.get(a.obj)) and a.target is not None)
    if not agents:
        return None
    agent = rng.choice(agents)
    act = step.actions[agent]
    return Mistake("wrong_target", _with(step, **{agent: replace(act, target=rng.choice(wrong[_obj(act)]))}))


def unreachable_pick(family: Family, state: SceneState, step: Step, rng: random.Random) -> Mistake | None:
    """The cube handed to a robot that cannot reach where it lies."""
    moves = []
    for agent in _acting(step, lambda a: a.obj in state.objects):
        where = state.objects[_obj(step.actions[agent])].position
        moves += [(agent, other.name) for other in family.agents
                  if other.name != agent and not other.reaches(where)]
    if not moves:
        return None
    agent, other = rng.choice(moves)
    return Mistake("unreachable_pick", _with(step, **{other: step.actions[agent], agent: Action(WAIT)}))


def _path_edit(step: Step, agent: str, k: int, point: Point) -> Step:
    act = step.actions[agent]
    path = list(act.path or ())
    x, y, z = point
    path[k] = (round(x, 3), round(y, 3), round(z, 3))
    return _with(step, **{agent: replace(act, path=tuple(path))})


def too_high(family: Family, state: SceneState, step: Step, rng: random.Random) -> Mistake | None:
    """A PATH point above the robots' reach in z."""
    agents = _acting(step, lambda a: bool(a.path))
    if not agents:
        return None
    agent = rng.choice(agents)
    path = _path(step.actions[agent])
    k = rng.randrange(len(path))
    x, y, _ = path[k]
    return Mistake("too_high", _path_edit(step, agent, k, (x, y, TOO_HIGH_Z)))


def wall_collision(family: Family, state: SceneState, step: Step, rng: random.Random) -> Mistake | None:
    """One of the last two waypoints moved into the wall the family names on the robot's side (Pack: the bin
    wall), as little as it takes."""
    walls = family.standin.walls
    agents = [a for a in _acting(step, lambda a: bool(a.path)) if a in walls]
    if not agents:
        return None
    agent = rng.choice(agents)
    path = _path(step.actions[agent])
    k = len(path) - 1 - rng.randrange(2)
    lo, hi = walls[agent]
    point = _point(np.clip(path[k], lo, hi))
    return Mistake("wall_collision", _path_edit(step, agent, k, point))


def robot_collision(family: Family, state: SceneState, step: Step, rng: random.Random) -> Mistake | None:
    """A waypoint where the other robot's gripper is at that step."""
    pairs = [(a, b) for a in _acting(step, lambda act: bool(act.path)) for b in step.actions
             if b != a and len(step.actions[b].path or ()) == len(_path(step.actions[a]))]
    if not pairs:
        return None
    agent, other = rng.choice(pairs)
    k = rng.randrange(len(_path(step.actions[agent])))
    return Mistake("robot_collision", _path_edit(step, agent, k, _path(step.actions[other])[k]))


def lone_actor(family: Family, state: SceneState, step: Step, rng: random.Random) -> Mistake | None:
    """One robot acts while the other idles, in a step the family wants every robot to act in together (Move
    Rope: one robot alone lifting or putting the rope)."""
    agents = _acting(step)
    if len(agents) < 2:
        return None
    idle = rng.choice(agents)
    return Mistake("lone_actor", _with(step, **{idle: family.idle_action(state, idle)}))


def early_release(family: Family, state: SceneState, step: Step, rng: random.Random) -> Mistake | None:
    """A robot releases an object before it holds it: its grasping action turned into the release the family's
    profile names for the object (Move Rope: an end PUT into the groove in the step the robots pick)."""
    releases = family.standin.early_releases
    agents = _acting(step, lambda a: a.obj in releases and a.target is None)
    if not agents:
        return None
    agent = rng.choice(agents)
    act = step.actions[agent]
    verb, target = releases[_obj(act)]
    return Mistake("early_release", _with(step, **{agent: Action(verb, act.obj, target, act.path)}))


def idle_round(family: Family, state: SceneState, step: Step, rng: random.Random) -> Mistake | None:
    """Poor but valid: every robot waits a round (where the family's rules allow it), one step more."""
    idle = Step({a.name: family.idle_action(state, a.name) for a in family.agents})
    return None if family.rule_violations(state, idle) else Mistake("idle_round", idle)


def detour(family: Family, state: SceneState, step: Step, rng: random.Random) -> Mistake | None:
    """Poor but valid: an object taken to an allowed place on the way (an extra hand-over) instead of its
    target, so that it needs another step; only a place the robot reaches, in a region no other object or
    action of the step uses, where the family's rules accept the step (else it is one more mistake, not a
    poor plan)."""
    return _retargeted("detour", family, state, step, rng, family.standin.detours, _free)


def misplaced(family: Family, state: SceneState, step: Step, rng: random.Random) -> Mistake | None:
    """Silent: an object put down at a place the rules accept but the task does not want (Sort: a cube moved to
    a plain panel away from its plate; Make Sandwich: a food put back on the table), where the robot reaches it
    and nothing else lies near; validation passes it, and the task is worse off than before the step."""
    return _retargeted("misplaced", family, state, step, rng, family.standin.misplacements, _clear)


def _retargeted(kind: str, family: Family, state: SceneState, step: Step, rng: random.Random,
                places: Mapping[str, tuple[str, ...]], free: Free) -> Mistake | None:
    """One acting robot's object sent to another of its `places` (tried in a seeded order), where the robot
    reaches it, `free` says the place is free and the family's rules accept the step."""
    agents = _acting(step, lambda a: a.obj in places and a.target is not None)
    rng.shuffle(agents)
    for agent in agents:
        act = step.actions[agent]
        targets = places[_obj(act)]
        for target in rng.sample(targets, len(targets)):
            if target == act.target:
                continue
            other = Action(act.verb, act.obj, target, act.path)
            changed = _with(step, **{agent: other})
            if _reached(family, state, agent, other) and free(family, state, step, agent, other) \
                    and not family.rule_violations(state, changed):
                return Mistake(kind, changed)
    return None


def _reached(family: Family, state: SceneState, agent: str, act: Action) -> bool:
    spec = family.agent(agent)
    return all(spec.reaches(ph.target.position) for ph in family.expand(state, agent, act) if ph.target)


def _free(family: Family, state: SceneState, step: Step, agent: str, act: Action) -> bool:
    """The region a detour puts its object down in holds no other object and is no other action's target."""
    place = [ph.target.position for ph in family.expand(state, agent, act) if ph.release and ph.target]
    if not place:
        return False
    region = family.region_of(_obj(act), place[-1])
    if region is None:
        return False
    taken = {family.region_of(o, _point(s.position)) for o, s in state.objects.items() if o != act.obj}
    taken |= {a.target for other, a in step.actions.items() if other != agent and a.target}
    taken |= {family.region_of(a.obj, _point(state.objects[a.obj].position)) for other, a in step.actions.items()
              if other != agent and a.obj in state.objects}
    return region not in taken


def _clear(family: Family, state: SceneState, step: Step, agent: str, act: Action) -> bool:
    """Where the action puts its object down is CLEARANCE from every other object and no other action's target."""
    place = [ph.target.position for ph in family.expand(state, agent, act) if ph.release and ph.target]
    if not place or any(a.target == act.target for other, a in step.actions.items() if other != agent):
        return False
    return all(np.hypot(*np.subtract(s.position[:2], place[-1][:2])) >= CLEARANCE
               for o, s in state.objects.items() if o != act.obj)


def postponed(family: Family, state: SceneState, step: Step, rng: random.Random) -> Mistake | None:
    """Poor but valid: of two or more robots acting in a round, one waits and acts a round later (Arrange
    Cabinet: Chad's PICK put off while the doors are held), one step more, where the rules accept it."""
    acting = _acting(step)
    if len(acting) < 2:
        return None
    rng.shuffle(acting)
    for agent in acting:
        poor = _with(step, **{agent: family.idle_action(state, agent)})
        if not family.rule_violations(state, poor):
            return Mistake("postponed", poor)
    return None


def copied_action(family: Family, state: SceneState, step: Step, rng: random.Random) -> Mistake | None:
    """A robot that should WAIT given the acting robot's action as well (Sweep Floor: Alice told to SWEEP with
    Bob, where she must WAIT), as an LLM does that assigns the round's one action to every robot."""
    acting = _acting(step)
    idle = [a for a, act in step.actions.items() if act.verb == WAIT]
    if len(acting) != 1 or not idle:
        return None
    return Mistake("copied_action", _with(step, **{rng.choice(idle): step.actions[acting[0]]}))


def forbidden_actor(family: Family, state: SceneState, step: Step, rng: random.Random) -> Mistake | None:
    """An object's action handed to a robot the rules forbid it, though its prompt says it can reach it (Arrange
    Cabinet: Chad told to take a door handle); the robot that had the action waits."""
    forbidden = family.standin.forbidden
    moves = [(agent, other) for agent in _acting(step) for other, objs in forbidden.items()
             if other != agent and step.actions[agent].obj in objs]
    if not moves:
        return None
    agent, other = rng.choice(moves)
    idle = family.idle_action(state, agent)
    return Mistake("forbidden_actor", _with(step, **{other: step.actions[agent], agent: idle}))


MAKERS: dict[str, Maker] = {maker.__name__: maker for maker in (
    missing_line, wrong_target, unreachable_pick, too_high, wall_collision, robot_collision, lone_actor,
    early_release, idle_round, detour, postponed, copied_action, forbidden_actor, misplaced)}


def makers_of(family: Family) -> list[Maker]:
    """The makers of the mistakes the family's profile names, in its order."""
    try:
        return [MAKERS[kind] for kind in family.standin.mistakes]
    except KeyError as e:
        raise UnknownName("mistake", e.args[0], list(MAKERS)) from None


def make_poor(family: Family, state: SceneState, step: Step, rng: random.Random,
              kinds: tuple[str, ...] | None = None) -> Mistake | None:
    """A valid plan of a kind the family's profile names (`kinds`, default its poor ones; its silent ones for a
    silent mistake), or None where none applies."""
    try:
        makers = [MAKERS[kind] for kind in (family.standin.poor if kinds is None else kinds)]
    except KeyError as e:
        raise UnknownName("mistake", e.args[0], list(MAKERS)) from None
    rng.shuffle(makers)
    return next((m for maker in makers if (m := maker(family, state, step, rng)) is not None), None)


def make_mistake(family: Family, state: SceneState, step: Step, rng: random.Random) -> Mistake:
    """One mistake of a kind the family's prompts invite, chosen uniformly among those that apply."""
    makers = makers_of(family)
    rng.shuffle(makers)
    for maker in makers:
        mistake = maker(family, state, step, rng)
        if mistake is not None:
            return mistake
    return missing_line(family, state, step, rng)

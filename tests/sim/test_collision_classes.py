"""The checker's contact classes leave out only contacts its rules always allow: with them, every verdict and
every reason is what MuJoCo's full contact list gives."""

import numpy as np
import pytest

from sim.collision import CollisionChecker


class EveryContact(CollisionChecker):
    """The checker as it was before contact classes: MuJoCo computes every contact, the rules sort them."""

    def _set_contact_classes(self, robot_geoms: list[int], supports: list[int]) -> None:
        m = self.model
        solid = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
        m.geom_contype[solid] = m.geom_conaffinity[solid] = 1
        m.body_contype[:] = m.body_conaffinity[:] = 1

    def _mark(self, obj: str, carried: bool) -> None:
        self.model.geom_margin[self._object_geoms[obj]] = self.margin if carried else 0.0


@pytest.mark.parametrize("family", ["pack_grocery", "arrange_cabinet", "move_rope", "make_sandwich"])
def test_contact_classes_change_no_verdict(cell_of, family: str) -> None:
    cell = cell_of(family)
    cell.reset(cell.family.sample(0))
    ours, every = cell.checker, EveryContact(cell.twin)
    ours.sync()
    every.sync()
    rng = np.random.default_rng(0)
    twin = cell.twin
    agent = next(iter(twin.robots))
    carried_hits = hits = 0
    for i in range(150):
        held = {}
        if i % 2:  # an object carried rigidly from where a random configuration found it
            obj = sorted(twin.objects)[i // 2 % len(twin.objects)]
            ours.set_configuration(np.clip(twin.home + rng.uniform(-0.5, 0.5, len(twin.home)), twin.lo, twin.hi), {})
            every.set_configuration(ours.data.qpos[twin.qadr].copy(), {})
            held = {agent: ours.hold(agent, obj)}
            assert held[agent].against == every.hold(agent, obj).against
        q = np.clip(twin.home + rng.uniform(-0.8, 0.8, len(twin.home)), twin.lo, twin.hi)
        allowed = ours.allowed(held, {})
        for threshold in (0.0, ours.margin):
            got = ours.collisions(q, allowed, threshold, held)
            assert got == every.collisions(q, allowed, threshold, held), (i, threshold, held)
            hits += bool(got)
            carried_hits += any(o in pair for h in held.values() for o in [h.obj] for pair in got)
        ours.sync()
        every.sync()
    assert hits > 10  # the configurations do run into things
    assert carried_hits > 0 or family == "move_rope"  # and carried objects into others

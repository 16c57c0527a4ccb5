"""A twin's fingerprint: a hash of what a plan's validation depends on (the compiled cell, the robots' limits,
the family's rules version, the validator's tolerances). A cache entry carries the fingerprint of the twin that
validated it; under another one it is stale: it is not served as it is until it is validated again."""

from __future__ import annotations

import hashlib

import numpy as np

from sim import validate
from sim.twin import Twin

# The compiled model's arrays that decide what physics and the checks see: where bodies and geoms are, their
# shapes, masses and friction, the joints' ranges and damping, the servos' gains, the time step.
MODEL_FIELDS = ("body_pos", "body_quat", "body_mass", "geom_type", "geom_size", "geom_pos", "geom_quat",
                "geom_friction", "jnt_range", "dof_damping", "actuator_gainprm", "actuator_biasprm")
VALIDATOR_RULES = (validate.START_TOL, validate.LIMIT_TOL, validate.RATE_TOL, validate.RESOLUTION,
                   validate.RATE_SLACK, validate.DERIVED_TOL)


def fingerprint(twin: Twin) -> str:
    """24 hex digits; the same for the same family, models and rules on every machine with this MuJoCo."""
    h = hashlib.sha256(f"{twin.family.name}:{twin.family.version}:{VALIDATOR_RULES!r}".encode())
    m = twin.model
    for name in MODEL_FIELDS:
        h.update(np.ascontiguousarray(getattr(m, name)).tobytes())
    h.update(np.float64(m.opt.timestep).tobytes())
    for limits in (twin.lo, twin.hi, twin.home, twin.vmax, twin.amax):
        h.update(np.ascontiguousarray(limits, dtype=float).tobytes())
    return h.hexdigest()[:24]

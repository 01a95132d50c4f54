"""Checks of the fluid state that a run makes at every step, in one pass without temporaries."""
import math
from collections import namedtuple

import numpy as np
from numba import njit, prange

from ..state import FLUID


@njit(cache=True)
def fluid_bounds(pos, kind, lo, hi) -> None:
    """The fluid particles' bounding box into lo[3] and hi[3] (lo = +inf, hi = -inf without
    fluid): whether any has left the domain, without a look at each (Simulation.remove_outflow)."""
    for axis in range(3):
        lo[axis] = math.inf
        hi[axis] = -math.inf
    for i in range(pos.shape[0]):
        if kind[i] == FLUID:
            for axis in range(3):
                lo[axis] = min(lo[axis], pos[i, axis])
                hi[axis] = max(hi[axis], pos[i, axis])


#: the outflow check as the loops take it (Simulation.outflow_check): the drains' boxes
#: (drain_lo, drain_hi: (n, 3)), what each face of the domain is (faces: (3, 2), axis by side
#: -, +: FACE_*), and the domain's corners lo, hi (3,)
OutflowCheck = namedtuple("OutflowCheck", ["drain_lo", "drain_hi", "faces", "lo", "hi"])
#: a face of the domain to the check: not checked (periodic, or y in 2D), water leaves through
#: it (an outflow face), or water beyond it has escaped (a closed face)
FACE_UNCHECKED, FACE_OUTFLOW, FACE_CLOSED = 0, 1, 2
#: what the check makes of a particle: it stays, a drain took it, it left through an outflow
#: face, or it escaped through a closed face (the run stops)
STAYS, DRAINED, OUTFLOW, ESCAPED = 0, 1, 2, 3


@njit(cache=True, inline="always")
def particle_leaving(i, pos, kind, check):
    """STAYS, DRAINED, OUTFLOW or ESCAPED for particle i (OutflowCheck): water inside a drain's
    box (its faces included) is drained; other water beyond a checked face leaves by the first
    such face, x before y before z and the low side before the high one."""
    if kind[i] != FLUID:
        return STAYS
    for d in range(check.drain_lo.shape[0]):
        inside = True
        for axis in range(3):
            if pos[i, axis] < check.drain_lo[d, axis] or pos[i, axis] > check.drain_hi[d, axis]:
                inside = False
        if inside:
            return DRAINED
    for axis in range(3):
        for side in range(2):
            face = check.faces[axis, side]
            beyond = (pos[i, axis] < check.lo[axis] if side == 0
                      else pos[i, axis] > check.hi[axis])
            if face != FACE_UNCHECKED and beyond:
                return OUTFLOW if face == FACE_OUTFLOW else ESCAPED
    return STAYS


@njit(cache=True, parallel=True)
def leaving_codes(pos, kind, check, codes):
    """codes[i] = particle_leaving(i)."""
    for i in prange(pos.shape[0]):
        codes[i] = particle_leaving(i, pos, kind, check)


def mark_leaving(pos, kind, check, codes) -> tuple:
    """codes[i] = particle_leaving(i); returns the counts (stays, drained, outflow, escaped)."""
    leaving_codes(pos, kind, check, codes)
    return tuple(int(c) for c in np.bincount(codes, minlength=4)[:4])


def leaving_mass(codes, mass, code) -> float:
    """The mass of the particles whose code is `code` (sum in index order)."""
    return float(mass[codes == code].sum())

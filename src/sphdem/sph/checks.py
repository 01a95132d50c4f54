"""Checks of the fluid state that a run makes at every step, in one pass without temporaries."""
import math

from numba import njit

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

"""Checks of the grain state that a run makes at every step, in one pass without temporaries
(with NumPy they made six arrays the size of the grain state per fluid step, ~3% of the paper
wall jet's time)."""
import math

from numba import njit


@njit(cache=True)
def first_non_finite(pos, vel) -> int:
    """The index of the first grain whose position or velocity is NaN or infinite, else -1."""
    for i in range(pos.shape[0]):
        for axis in range(3):
            if not (math.isfinite(pos[i, axis]) and math.isfinite(vel[i, axis])):
                return i
    return -1


@njit(cache=True)
def first_moving(vel, omega) -> int:
    """The index of the first grain with a velocity or spin component that is not zero, else
    -1 (GrainSystem.motionless: a bed held or asleep)."""
    for i in range(vel.shape[0]):
        for axis in range(3):
            if vel[i, axis] != 0.0 or omega[i, axis] != 0.0:
                return i
    return -1


@njit(cache=True)
def first_outside(pos, lo, hi) -> int:
    """The index of the first grain outside the box [lo, hi], else -1 (finite positions)."""
    for i in range(pos.shape[0]):
        for axis in range(3):
            if pos[i, axis] < lo[axis] or pos[i, axis] > hi[axis]:
                return i
    return -1

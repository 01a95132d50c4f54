"""Velocity Verlet for the grains (paper Eqs. 24-27, the leapfrog form):

    v(t + dt/2) = v(t) + dt/2 F(t)/m,   x(t + dt) = x(t) + dt v(t + dt/2)      (first half)
    F(t + dt) from the contacts at x(t + dt), v(t + dt/2)
    v(t + dt)  = v(t + dt/2) + dt/2 F(t + dt)/m                                (second half)

and the same for the spin with T/I. In 2D only x, z and the spin about y are integrated.
"""
import math

from numba import njit, prange

from ..state import FIXED_GRAIN


@njit(cache=True, inline="always")
def kick_grain(i, vel, omega, mass, inertia, force, torque, half_dt, prm):
    """v_i += half_dt F_i/m_i, and w_i += half_dt T_i/I_i where rotation is on (2D: x, z and
    the spin about y)."""
    inv_m = half_dt / mass[i]
    vel[i, 0] += force[i, 0] * inv_m
    vel[i, 2] += force[i, 2] * inv_m
    if prm.dim == 3:
        vel[i, 1] += force[i, 1] * inv_m
    if prm.rotation:
        inv_i = half_dt / inertia[i]
        omega[i, 1] += torque[i, 1] * inv_i
        if prm.dim == 3:
            omega[i, 0] += torque[i, 0] * inv_i
            omega[i, 2] += torque[i, 2] * inv_i


@njit(cache=True, inline="always")
def drift_grain(i, pos, vel, omega, mass, inertia, force, torque, kick_dt, dt, prm, domain_lo,
                box):
    """Kick grain i by kick_dt and drift it by dt, wrapping around periodic axes (box > 0);
    returns its new speed."""
    kick_grain(i, vel, omega, mass, inertia, force, torque, kick_dt, prm)
    for a in range(3):
        pos[i, a] += dt * vel[i, a]
        if box[a] > 0.0:
            pos[i, a] = domain_lo[a] + (pos[i, a] - domain_lo[a]) % box[a]
    return math.sqrt(vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2)


@njit(cache=True, parallel=True)
def first_half(grains, kick_dt, dt, prm, domain_lo, box):
    """Kick by kick_dt (dt/2; or dt, which fuses the last step's second half-kick into this
    one) and drift by dt (drift_grain); returns the largest speed (for the Verlet-list skin).
    grains: state.GrainArrays."""
    pos, vel, omega, mass, inertia, kind = (grains.pos, grains.vel, grains.omega, grains.mass,
                                            grains.inertia, grains.kind)
    force, torque = grains.force, grains.torque
    v_max = 0.0
    for i in prange(pos.shape[0]):
        if kind[i] == FIXED_GRAIN:
            continue
        v_max = max(v_max, drift_grain(i, pos, vel, omega, mass, inertia, force, torque,
                                       kick_dt, dt, prm, domain_lo, box))
    return v_max


@njit(cache=True, parallel=True)
def second_half(grains, dt, prm):
    """Kick by dt/2 with the new forces. grains: state.GrainArrays."""
    vel, omega, mass, inertia, kind = (grains.vel, grains.omega, grains.mass, grains.inertia,
                                       grains.kind)
    force, torque = grains.force, grains.torque
    for i in prange(vel.shape[0]):
        if kind[i] != FIXED_GRAIN:
            kick_grain(i, vel, omega, mass, inertia, force, torque, 0.5 * dt, prm)

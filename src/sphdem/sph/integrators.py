"""Time integrators of the fluid: the Verlet scheme (one rate evaluation per step) and the
symplectic position-Verlet scheme (two). Both move fluid particles only."""
from numba import njit, prange

from ..state import FLUID


@njit(cache=True, inline="always")
def wrap_periodic(x, lo, length):
    """Bring a coordinate back into [lo, lo + L) along a periodic axis (L = 0: open axis)."""
    if length > 0.0:
        if x < lo:
            x += length
        elif x >= lo + length:
            x -= length
    return x


@njit(cache=True, parallel=True)
def integrate_fluid(fluid, previous, dt, euler, lo, box):
    """Verlet scheme (Verlet 1967, as in DualSPHysics):
    v^{n+1} = v^{n-1} + 2 dt a^n, rho^{n+1} = rho^{n-1} + 2 dt drho^n,
    x^{n+1} = x^n + dt v^n + dt^2/2 a^n; on `euler` steps v and rho take a plain Euler step
    from level n instead, which damps the odd-even mode of the two-level recurrence.
    Periodic axes wrap into [lo, lo + L). previous: state.LevelArrays, level n - 1 (its pos is
    not used)."""
    pos, vel, rho, acc, drho, kind = (fluid.pos, fluid.vel, fluid.rho, fluid.acc, fluid.drho,
                                      fluid.kind)
    vel_prev, rho_prev = previous.vel, previous.rho
    for i in prange(pos.shape[0]):
        if kind[i] != FLUID:
            continue
        rho_old = rho[i]
        if euler:
            rho[i] = rho_old + dt * drho[i]
        else:
            rho[i] = rho_prev[i] + 2.0 * dt * drho[i]
        rho_prev[i] = rho_old
        for d in range(3):
            v_old = vel[i, d]
            x = pos[i, d] + dt * v_old + 0.5 * dt * dt * acc[i, d]
            if euler:
                vel[i, d] = v_old + dt * acc[i, d]
            else:
                vel[i, d] = vel_prev[i, d] + 2.0 * dt * acc[i, d]
            vel_prev[i, d] = v_old
            pos[i, d] = wrap_periodic(x, lo[d], box[d])


@njit(cache=True, parallel=True)
def symplectic_predict(fluid, start, dt, lo, box):
    """Symplectic position Verlet (Leimkuhler et al. 1996; DualSPHysics' Symplectic),
    predictor: keep level n in `start` (state.LevelArrays), then x, v, rho advance by dt/2 with
    the rates at n."""
    pos, vel, rho, acc, drho, kind = (fluid.pos, fluid.vel, fluid.rho, fluid.acc, fluid.drho,
                                      fluid.kind)
    pos_start, vel_start, rho_start = start.pos, start.vel, start.rho
    half = 0.5 * dt
    for i in prange(pos.shape[0]):
        if kind[i] != FLUID:
            continue
        rho_start[i] = rho[i]
        rho[i] += half * drho[i]
        for d in range(3):
            pos_start[i, d] = pos[i, d]
            vel_start[i, d] = vel[i, d]
            pos[i, d] = wrap_periodic(pos[i, d] + half * vel[i, d], lo[d], box[d])
            vel[i, d] += half * acc[i, d]


@njit(cache=True, parallel=True)
def symplectic_correct(fluid, start, dt, lo, box):
    """Corrector with the rates at n+1/2: v^{n+1} = v^n + dt a, x^{n+1} = x^n + dt (v^n + v^{n+1})/2,
    rho^{n+1} = rho^n + dt drho; level n from `start` (state.LevelArrays)."""
    pos, vel, rho, acc, drho, kind = (fluid.pos, fluid.vel, fluid.rho, fluid.acc, fluid.drho,
                                      fluid.kind)
    pos_start, vel_start, rho_start = start.pos, start.vel, start.rho
    for i in prange(pos.shape[0]):
        if kind[i] != FLUID:
            continue
        rho[i] = rho_start[i] + dt * drho[i]
        for d in range(3):
            v_new = vel_start[i, d] + dt * acc[i, d]
            x = pos_start[i, d] + 0.5 * dt * (vel_start[i, d] + v_new)
            vel[i, d] = v_new
            pos[i, d] = wrap_periodic(x, lo[d], box[d])

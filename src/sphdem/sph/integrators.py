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


# The loops take each array of a bundle under its own name before the prange, and the bodies
# return what the loops store: with a tuple unpack of the bundle's arrays, or with the stores
# inside an inlined body, Numba 0.68's parfor lowering lost the writes to rho (the Verlet
# scheme kept every density at its start value from b41e3b9 on; tests/unit/test_integrators.py).


@njit(cache=True, inline="always")
def verlet_particle(i, fluid, previous, dt, euler):
    """Fluid particle i's (rho, x, y, z, vx, vy, vz) at n + 1 by the Verlet scheme
    (integrate_fluid), before the periodic wrap: the particle body."""
    pos, vel, rho, acc, drho = fluid.pos, fluid.vel, fluid.rho, fluid.acc, fluid.drho
    vel_prev, rho_prev = previous.vel, previous.rho
    if euler:
        rho_new = rho[i] + dt * drho[i]
        v0 = vel[i, 0] + dt * acc[i, 0]
        v1 = vel[i, 1] + dt * acc[i, 1]
        v2 = vel[i, 2] + dt * acc[i, 2]
    else:
        rho_new = rho_prev[i] + 2.0 * dt * drho[i]
        v0 = vel_prev[i, 0] + 2.0 * dt * acc[i, 0]
        v1 = vel_prev[i, 1] + 2.0 * dt * acc[i, 1]
        v2 = vel_prev[i, 2] + 2.0 * dt * acc[i, 2]
    half_dt2 = 0.5 * dt * dt
    return (rho_new, pos[i, 0] + dt * vel[i, 0] + half_dt2 * acc[i, 0],
            pos[i, 1] + dt * vel[i, 1] + half_dt2 * acc[i, 1],
            pos[i, 2] + dt * vel[i, 2] + half_dt2 * acc[i, 2], v0, v1, v2)


@njit(cache=True, parallel=True)
def integrate_fluid(fluid, previous, dt, euler, lo, box):
    """Verlet scheme (Verlet 1967, as in DualSPHysics):
    v^{n+1} = v^{n-1} + 2 dt a^n, rho^{n+1} = rho^{n-1} + 2 dt drho^n,
    x^{n+1} = x^n + dt v^n + dt^2/2 a^n; on `euler` steps v and rho take a plain Euler step
    from level n instead, which damps the odd-even mode of the two-level recurrence.
    Periodic axes wrap into [lo, lo + L). previous: state.LevelArrays, level n - 1 (its pos is
    not used), which takes level n. The body: verlet_particle."""
    kind = fluid.kind
    pos = fluid.pos
    vel = fluid.vel
    rho = fluid.rho
    vel_prev = previous.vel
    rho_prev = previous.rho
    for i in prange(kind.shape[0]):
        if kind[i] != FLUID:
            continue
        rho_new, x0, x1, x2, v0, v1, v2 = verlet_particle(i, fluid, previous, dt, euler)
        rho_prev[i] = rho[i]
        rho[i] = rho_new
        vel_prev[i, 0] = vel[i, 0]
        vel_prev[i, 1] = vel[i, 1]
        vel_prev[i, 2] = vel[i, 2]
        vel[i, 0] = v0
        vel[i, 1] = v1
        vel[i, 2] = v2
        pos[i, 0] = wrap_periodic(x0, lo[0], box[0])
        pos[i, 1] = wrap_periodic(x1, lo[1], box[1])
        pos[i, 2] = wrap_periodic(x2, lo[2], box[2])


@njit(cache=True, inline="always")
def predict_particle(i, fluid, dt):
    """Fluid particle i's (rho, x, y, z, vx, vy, vz) at n + 1/2 by the symplectic predictor
    (symplectic_predict), before the periodic wrap: the particle body."""
    pos, vel, rho, acc, drho = fluid.pos, fluid.vel, fluid.rho, fluid.acc, fluid.drho
    half = 0.5 * dt
    return (rho[i] + half * drho[i], pos[i, 0] + half * vel[i, 0],
            pos[i, 1] + half * vel[i, 1], pos[i, 2] + half * vel[i, 2],
            vel[i, 0] + half * acc[i, 0], vel[i, 1] + half * acc[i, 1],
            vel[i, 2] + half * acc[i, 2])


@njit(cache=True, parallel=True)
def symplectic_predict(fluid, start, dt, lo, box):
    """Symplectic position Verlet (Leimkuhler et al. 1996; DualSPHysics' Symplectic),
    predictor: keep level n in `start` (state.LevelArrays), then x, v, rho advance by dt/2 with
    the rates at n. The body: predict_particle."""
    kind = fluid.kind
    pos = fluid.pos
    vel = fluid.vel
    rho = fluid.rho
    pos_start = start.pos
    vel_start = start.vel
    rho_start = start.rho
    for i in prange(kind.shape[0]):
        if kind[i] != FLUID:
            continue
        rho_half, x0, x1, x2, v0, v1, v2 = predict_particle(i, fluid, dt)
        rho_start[i] = rho[i]
        rho[i] = rho_half
        for d in range(3):
            pos_start[i, d] = pos[i, d]
            vel_start[i, d] = vel[i, d]
        pos[i, 0] = wrap_periodic(x0, lo[0], box[0])
        pos[i, 1] = wrap_periodic(x1, lo[1], box[1])
        pos[i, 2] = wrap_periodic(x2, lo[2], box[2])
        vel[i, 0] = v0
        vel[i, 1] = v1
        vel[i, 2] = v2


@njit(cache=True, inline="always")
def correct_particle(i, fluid, start, dt):
    """Fluid particle i's (rho, x, y, z, vx, vy, vz) at n + 1 by the symplectic corrector
    (symplectic_correct), before the periodic wrap: the particle body."""
    acc, drho = fluid.acc, fluid.drho
    pos_start, vel_start, rho_start = start.pos, start.vel, start.rho
    v0 = vel_start[i, 0] + dt * acc[i, 0]
    v1 = vel_start[i, 1] + dt * acc[i, 1]
    v2 = vel_start[i, 2] + dt * acc[i, 2]
    return (rho_start[i] + dt * drho[i], pos_start[i, 0] + 0.5 * dt * (vel_start[i, 0] + v0),
            pos_start[i, 1] + 0.5 * dt * (vel_start[i, 1] + v1),
            pos_start[i, 2] + 0.5 * dt * (vel_start[i, 2] + v2), v0, v1, v2)


@njit(cache=True, parallel=True)
def symplectic_correct(fluid, start, dt, lo, box):
    """Corrector with the rates at n+1/2: v^{n+1} = v^n + dt a, x^{n+1} = x^n + dt (v^n + v^{n+1})/2,
    rho^{n+1} = rho^n + dt drho; level n from `start` (state.LevelArrays). The body:
    correct_particle."""
    kind = fluid.kind
    pos = fluid.pos
    vel = fluid.vel
    rho = fluid.rho
    for i in prange(kind.shape[0]):
        if kind[i] != FLUID:
            continue
        rho_new, x0, x1, x2, v0, v1, v2 = correct_particle(i, fluid, start, dt)
        rho[i] = rho_new
        pos[i, 0] = wrap_periodic(x0, lo[0], box[0])
        pos[i, 1] = wrap_periodic(x1, lo[1], box[1])
        pos[i, 2] = wrap_periodic(x2, lo[2], box[2])
        vel[i, 0] = v0
        vel[i, 1] = v1
        vel[i, 2] = v2


@njit(cache=True, parallel=True)
def move_body(pos, vel, pos_ref, body, which, offset, velocity):
    """The boundary particles of moving body `which` follow its prescribed motion:
    x = x_ref + offset(t), v = v(t) (motion.py gives offset and v at t)."""
    for i in prange(pos.shape[0]):
        if body[i] == which:
            for d in range(3):
                pos[i, d] = pos_ref[i, d] + offset[d]
                vel[i, d] = velocity[d]


def add_acceleration(acc, extra) -> None:
    """acc += extra, in place: the grains' reaction (held fixed through the fluid step) onto the
    fluid's own dv/dt."""
    acc += extra

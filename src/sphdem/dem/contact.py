"""One contact, composed of its separate parts: a normal law (elastic force and dashpot), the
tangential spring with history and the Coulomb cap (Eq. 23), and optional rolling resistance.

Two contact laws share one signature, so a loop takes either (CONTACT_LAWS, `dem.contact`):
- `linear_spring_dashpot`: the paper's Eqs. 22-23, constant K^n and K^s;
- `hertz_mindlin`: Hertz's normal force and Mindlin's no-slip tangential stiffness, both growing
  with the overlap, with Tsuji's damping (hertz.py).
Both take the pair's m* and R* and whether the other body is a wall (which picks E*, G*).
The same functions serve grain-grain, grain-fixed-grain and grain-wall contacts; the caller
supplies the geometry (normal, overlap) and the kinematics of the contact.
"""
import math

from numba import njit

from .hertz import (hertz_damping_coefficient, hertz_elastic_energy, hertz_normal_force,
                    mindlin_tangential_stiffness)
from .laws import coulomb_scale, dashpot_coefficient, rolling_torque, spring_dashpot_force


@njit(cache=True, inline="always")
def normal_dashpot(mass_eff, prm):
    """eta^n of the linear law: given, or beta sqrt(m* K^n) from the restitution."""
    if prm.fixed_dashpot >= 0.0:
        return prm.fixed_dashpot
    return dashpot_coefficient(prm.damping_factor, mass_eff, prm.normal_stiffness)


@njit(cache=True, inline="always")
def tangential_spring(nx, ny, nz, rvx, rvy, rvz, vn, sx, sy, sz, dt, kt, gt, fn, friction):
    """The tangential force -k_t s - eta_t v_t capped at mu |F_n| (Eq. 23), with the spring s
    rotated into the current tangent plane and stretched by v_t dt; while sliding, the spring
    holds just the capped force. Returns (ftx, fty, ftz, sx, sy, sz, sliding)."""
    tvx = rvx - vn * nx
    tvy = rvy - vn * ny
    tvz = rvz - vn * nz
    sn = sx * nx + sy * ny + sz * nz
    sx -= sn * nx
    sy -= sn * ny
    sz -= sn * nz
    sx += tvx * dt
    sy += tvy * dt
    sz += tvz * dt
    ftx = -kt * sx - gt * tvx
    fty = -kt * sy - gt * tvy
    ftz = -kt * sz - gt * tvz
    scale = coulomb_scale(math.sqrt(ftx * ftx + fty * fty + ftz * ftz), fn, friction)
    if scale >= 1.0:
        return ftx, fty, ftz, sx, sy, sz, 0
    ftx *= scale
    fty *= scale
    ftz *= scale
    if kt > 0.0:
        sx = -(ftx + gt * tvx) / kt
        sy = -(fty + gt * tvy) / kt
        sz = -(ftz + gt * tvz) / kt
    return ftx, fty, ftz, sx, sy, sz, 1


@njit(cache=True, inline="always")
def linear_spring_dashpot(nx, ny, nz, overlap, rvx, rvy, rvz, sx, sy, sz, dt, mass_eff,
                          radius_eff, against_wall, prm):
    """Force on grain i from one contact by the paper's linear law, F^n = K^n delta + eta^n
    d(delta)/dt (Eq. 22) and the tangential spring K^s (Eq. 23); R* and the wall flag do not
    enter it.

    n: unit normal from j to i; rv: velocity of i's contact point relative to j's;
    s: the tangential spring elongation carried from the last step (history).
    Returns (fx, fy, fz, sx, sy, sz, normal_force, elastic_energy, sliding), sliding = 1 when
    the tangential force sits on the Coulomb limit (the yielding state of docs/paper_model.md 4.4)."""
    vn = rvx * nx + rvy * ny + rvz * nz
    dashpot = normal_dashpot(mass_eff, prm)
    fn = spring_dashpot_force(prm.normal_stiffness, dashpot, overlap, -vn)
    if prm.limit_damping and fn < 0.0:
        fn = 0.0
    kt = prm.tangential_stiffness
    ftx, fty, ftz, sx, sy, sz, sliding = tangential_spring(
        nx, ny, nz, rvx, rvy, rvz, vn, sx, sy, sz, dt, kt,
        prm.tangential_damping_ratio * dashpot, fn, prm.friction)
    energy = 0.5 * prm.normal_stiffness * overlap * overlap
    energy += 0.5 * kt * (sx * sx + sy * sy + sz * sz)
    return (fn * nx + ftx, fn * ny + fty, fn * nz + ftz, sx, sy, sz, fn, energy, sliding)


@njit(cache=True, inline="always")
def hertz_mindlin(nx, ny, nz, overlap, rvx, rvy, rvz, sx, sy, sz, dt, mass_eff, radius_eff,
                  against_wall, prm):
    """Force on grain i from one contact by Hertz-Mindlin: F^n = (4/3) E* sqrt(R*) delta^(3/2)
    + eta d(delta)/dt with eta = alpha sqrt(m* K) delta^(1/4) (Tsuji et al. 1992), and the
    tangential spring k_t = 8 G* sqrt(R* delta) (Mindlin 1949) with eta_t =
    tangential_damping_ratio x eta, capped by Coulomb. Arguments and returns as
    linear_spring_dashpot's; E*, G* are the wall's pair when against_wall."""
    vn = rvx * nx + rvy * ny + rvz * nz
    modulus = prm.wall_contact_modulus if against_wall else prm.contact_modulus
    shear = prm.wall_contact_shear_modulus if against_wall else prm.contact_shear_modulus
    elastic = hertz_normal_force(modulus, radius_eff, overlap)
    dashpot = hertz_damping_coefficient(prm.hertz_damping, mass_eff, modulus, radius_eff,
                                        overlap)
    fn = elastic - dashpot * vn
    if prm.limit_damping and fn < 0.0:
        fn = 0.0
    kt = mindlin_tangential_stiffness(shear, radius_eff, overlap)
    ftx, fty, ftz, sx, sy, sz, sliding = tangential_spring(
        nx, ny, nz, rvx, rvy, rvz, vn, sx, sy, sz, dt, kt,
        prm.tangential_damping_ratio * dashpot, fn, prm.friction)
    energy = hertz_elastic_energy(elastic, overlap) + 0.5 * kt * (sx * sx + sy * sy + sz * sz)
    return (fn * nx + ftx, fn * ny + fty, fn * nz + ftz, sx, sy, sz, fn, energy, sliding)


#: dem.contact -> its law (the schema's Literal lists the same names; a test holds them equal)
CONTACT_LAWS = {"linear": linear_spring_dashpot, "hertz-mindlin": hertz_mindlin}


@njit(cache=True, inline="always")
def contact_point_velocity(nx, ny, nz, vx, vy, vz, lever_x, lever_y, lever_z):
    """Relative velocity of the contact point of i against j: v_i - v_j - (R_i w_i + R_j w_j) x n,
    with lever = R_i w_i + R_j w_j."""
    cx = lever_y * nz - lever_z * ny
    cy = lever_z * nx - lever_x * nz
    cz = lever_x * ny - lever_y * nx
    return vx - cx, vy - cy, vz - cz


@njit(cache=True, inline="always")
def contact_torque(radius, nx, ny, nz, fx, fy, fz):
    """Torque on i about its centre from a force at its contact point -R_i n: (-R_i n) x F."""
    return (-radius * (ny * fz - nz * fy), -radius * (nz * fx - nx * fz),
            -radius * (nx * fy - ny * fx))


@njit(cache=True, inline="always")
def rolling_resistance(wx, wy, wz, normal_force, radius_eff, inertia, dt, prm):
    """Torque opposing the relative spin w = w_i - w_j (zero when rolling friction is off)."""
    if prm.rolling_friction <= 0.0:
        return 0.0, 0.0, 0.0
    spin = math.sqrt(wx * wx + wy * wy + wz * wz)
    if spin <= 0.0:
        return 0.0, 0.0, 0.0
    m = rolling_torque(prm.rolling_friction, radius_eff, normal_force, spin, inertia, dt)
    return -m * wx / spin, -m * wy / spin, -m * wz / spin

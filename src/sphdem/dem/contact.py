"""One contact, composed of its separate parts: normal spring-dashpot (Eq. 22), tangential
spring with history and the Coulomb cap (Eq. 23), and optional rolling resistance.

The same function serves grain-grain, grain-fixed-grain and grain-wall contacts; the caller
supplies the geometry (normal, overlap) and the kinematics of the contact.
"""
import math

from numba import njit

from .laws import coulomb_scale, dashpot_coefficient, rolling_torque, spring_dashpot_force


@njit(cache=True, inline="always")
def normal_dashpot(mass_eff, prm):
    if prm.fixed_dashpot >= 0.0:
        return prm.fixed_dashpot
    return dashpot_coefficient(prm.damping_factor, mass_eff, prm.normal_stiffness)


@njit(cache=True, inline="always")
def contact_force(nx, ny, nz, overlap, rvx, rvy, rvz, sx, sy, sz, dt, mass_eff, prm):
    """Force on grain i from one contact, and the updated tangential spring.

    n: unit normal from j to i; rv: velocity of i's contact point relative to j's;
    s: the tangential spring elongation carried from the last step (history).
    Returns (fx, fy, fz, sx, sy, sz, normal_force, elastic_energy, sliding), sliding = 1 when
    the tangential force sits on the Coulomb limit (the yielding state of MODEL.md 4.4)."""
    vn = rvx * nx + rvy * ny + rvz * nz
    dashpot = normal_dashpot(mass_eff, prm)
    fn = spring_dashpot_force(prm.normal_stiffness, dashpot, overlap, -vn)
    if prm.limit_damping and fn < 0.0:
        fn = 0.0
    # tangential relative velocity and the spring, rotated into the current tangent plane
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
    kt = prm.tangential_stiffness
    gt = prm.tangential_damping_ratio * dashpot
    ftx = -kt * sx - gt * tvx
    fty = -kt * sy - gt * tvy
    ftz = -kt * sz - gt * tvz
    ft = math.sqrt(ftx * ftx + fty * fty + ftz * ftz)
    scale = coulomb_scale(ft, fn, prm.friction)
    sliding = 1 if scale < 1.0 else 0
    if scale < 1.0:
        # sliding: the force sits on the Coulomb limit and the spring holds just that force
        ftx *= scale
        fty *= scale
        ftz *= scale
        if kt > 0.0:
            sx = -(ftx + gt * tvx) / kt
            sy = -(fty + gt * tvy) / kt
            sz = -(ftz + gt * tvz) / kt
    energy = 0.5 * prm.normal_stiffness * overlap * overlap
    if kt > 0.0:
        energy += 0.5 * kt * (sx * sx + sy * sy + sz * sz)
    return (fn * nx + ftx, fn * ny + fty, fn * nz + ftz, sx, sy, sz, fn, energy, sliding)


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

"""Pair-loop drivers of the fluid step. Each loops over particles in parallel (gather form:
particle i sums over its neighbour list, so no two threads write the same entry) and calls the
laws of laws.py, kernels.py, eos.py and rheology.py. No physical constant is written here.
"""
import numpy as np
from numba import njit, prange

from ..neighbors import minimum_image, with_open_axes
from ..state import FLUID
from .eos import tait_density, tait_pressure
from .kernels import kernel_value
from .laws import (arithmetic_mean_viscosity, artificial_viscosity_term, continuity_term,
                   density_diffusion_term, harmonic_mean_viscosity, hydrostatic_density_jump,
                   hydrostatic_extrapolation, intrinsic_density, laminar_viscosity_morris,
                   pair_mass_and_density, pressure_term, pressure_term_density_product,
                   wall_pair_pressure, wall_pair_pressure_squared)
from .pairs import pair_gradient, pair_weight
from .params import (DIFFUSION_FOURTAKAS, DIFFUSION_NONE, MORRIS, PAIR_VISCOSITY_HARMONIC,
                     PRESSURE_DENSITY_PRODUCT, STRESS, STRESS_DOUBLE_SUM, WALL_BODY_ALL,
                     YIELD_CONSTANT, YIELD_MOHR_COULOMB)
from .rheology import (bounded_viscosity, mixed_viscosity, mohr_coulomb_yield_stress,
                       papanastasiou_viscosity, shear_rate_from_strain_rate)
from .specialise import Specialised, with_models


@njit(cache=True, inline="always")
def particle_pressure(i, fluid, prm):
    """P_i from the Tait law (Eq. 18) of the intrinsic density rho_i / eps_i: the particle
    body of fluid_pressure."""
    return tait_pressure(fluid.rho[i] / fluid.porosity[i], prm.rest_density, prm.stiffness_b,
                         prm.eos_exponent, prm.background_pressure)


@njit(cache=True, parallel=True)
def fluid_pressure(fluid, prm):
    """P_i from the Tait law (Eq. 18) of the intrinsic density rho_i / eps_i for every fluid
    particle (eps = 1 but in the averaged coupling). The body: particle_pressure."""
    # one name per line: under Numba 0.68's parfor lowering, this loop's writes to `pressure`
    # were lost when the four were taken in one tuple unpack that included `porosity`
    kind = fluid.kind
    pressure = fluid.pressure
    for i in prange(kind.shape[0]):
        if kind[i] == FLUID:
            pressure[i] = particle_pressure(i, fluid, prm)


@njit(cache=True, inline="always")
def wall_pair_sums(w, j, ga_x, ga_y, ga_z, fluid, box, prm):
    """What boundary particle w takes from fluid particle j for its state (wall_state): the
    kernel weight W, the extrapolated pressure P_j + rho_j (g - a_w).(x_w - x_j) times W
    (Adami et al. 2012, Eq. 27; with prm.wall_body_force = WALL_BODY_ALL the grains' reaction
    f_j joins g - a_w and rho_j is the superficial density, else rho_j is the intrinsic one),
    and v_j W. The pair body of wall_state; (0, 0, 0, 0, 0) beyond the support."""
    rx, ry, rz, wk = pair_weight(fluid.pos, w, fluid.pos, j, box, prm)
    if wk == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    pressure, rho, vel = fluid.pressure, fluid.rho, fluid.vel
    if prm.wall_body_force == WALL_BODY_ALL:
        coupling_acc = fluid.coupling_acc
        share = hydrostatic_extrapolation(
            pressure[j], rho[j], (ga_x + coupling_acc[j, 0]) * rx
            + (ga_y + coupling_acc[j, 1]) * ry + (ga_z + coupling_acc[j, 2]) * rz)
    else:
        share = hydrostatic_extrapolation(pressure[j], rho[j] / fluid.porosity[j],
                                          ga_x * rx + ga_y * ry + ga_z * rz)
    return wk, share * wk, vel[j, 0] * wk, vel[j, 1] * wk, vel[j, 2] * wk


@njit(cache=True, inline="always")
def wall_particle_state(w, fluid, pairs, box, wall_acc, prm):
    """Boundary particle w's (pressure, density, ghost velocity x, y, z) from the fluid in its
    row of `pairs`: Adami et al. 2012's extrapolation (wall_pair_sums per pair), the density
    from the inverse Tait law and the ghost velocity 2 v_w - <v_fluid>. The particle body of
    wall_state, which a backend's loop calls once per boundary particle."""
    vel, kind = fluid.vel, fluid.kind
    table, counts = pairs.table, pairs.counts
    sum_w = 0.0
    sum_p = 0.0
    svx = 0.0
    svy = 0.0
    svz = 0.0
    gax = prm.gx - wall_acc[w, 0]
    gay = prm.gy - wall_acc[w, 1]
    gaz = prm.gz - wall_acc[w, 2]
    for k in range(counts[w]):
        j = table[w, k]
        if kind[j] != FLUID:
            continue
        wk, pk, vxk, vyk, vzk = wall_pair_sums(w, j, gax, gay, gaz, fluid, box, prm)
        if wk == 0.0:
            continue
        sum_w += wk
        sum_p += pk
        svx += vxk
        svy += vyk
        svz += vzk
    if sum_w > 0.0:
        # no tension at a wall: a free surface near the wall would otherwise suck fluid in
        p_w = max(sum_p / sum_w, prm.background_pressure)
        rho_w = tait_density(p_w, prm.rest_density, prm.stiffness_b, prm.eos_exponent,
                             prm.background_pressure)
        return (p_w, rho_w, 2.0 * vel[w, 0] - svx / sum_w, 2.0 * vel[w, 1] - svy / sum_w,
                2.0 * vel[w, 2] - svz / sum_w)
    return prm.background_pressure, prm.rest_density, vel[w, 0], vel[w, 1], vel[w, 2]


@njit(cache=True, parallel=True)
def wall_state(fluid, pairs, box, wall_acc, prm):
    """Boundary particles (Adami et al. 2012): pressure extrapolated from the fluid with the
    hydrostatic correction (Eq. 27 there; wall_pair_sums, the pair body), density from the
    inverse Tait law, and the no-slip ghost velocity 2 v_w - <v_fluid> used by the viscous
    terms. The wall pressure is floored at the background pressure (no tension at walls). A
    boundary particle with no fluid in reach keeps P = 0, rho = rho0 and its own velocity. The
    hydrostatic correction takes the water's intrinsic density (rho_j / eps_j) and so does the
    wall's rho. With prm.wall_body_force = WALL_BODY_ALL the correction takes every body force
    on the water, P_w = P_j + rho_j (g + f_j - a_w).(x_w - x_j), f_j the grains' reaction
    (coupling_acc) and rho_j the superficial density: the balance of the averaged momentum
    equation at rest, grad P = eps rho (g + f) (docs/model.md). The body: wall_particle_state."""
    rho = fluid.rho  # one name per line: see fluid_rates
    pressure = fluid.pressure
    kind = fluid.kind
    ghost_vel = fluid.ghost_vel
    for w in prange(rho.shape[0]):
        if kind[w] == FLUID:
            continue
        p_w, rho_w, gx, gy, gz = wall_particle_state(w, fluid, pairs, box, wall_acc, prm)
        pressure[w] = p_w
        rho[w] = rho_w
        ghost_vel[w, 0] = gx
        ghost_vel[w, 1] = gy
        ghost_vel[w, 2] = gz


@njit(cache=True, inline="always")
def velocity_gradient_pair(j, vi0, vi1, vi2, f, vel, ghost_vel, kind, mass, rho):
    """Particle j's weighted velocity difference in Eq. 13's sum for grad v at i,
    (m_j / rho_j) F_ij (v_j - v_i), v_j the ghost velocity of a boundary neighbour and
    v_i = (vi0, vi1, vi2) i's own (or its ghost's); the loop takes its outer product with
    r = x_i - x_j. The pair body of strain_rate_and_viscosity."""
    if kind[j] == FLUID:
        dv0 = vel[j, 0] - vi0
        dv1 = vel[j, 1] - vi1
        dv2 = vel[j, 2] - vi2
    else:
        dv0 = ghost_vel[j, 0] - vi0
        dv1 = ghost_vel[j, 1] - vi1
        dv2 = ghost_vel[j, 2] - vi2
    vf = mass[j] / rho[j] * f
    return vf * dv0, vf * dv1, vf * dv2


@njit(cache=True, inline="always")
def viscosity_of_strain(i, g00, g11, g22, exy, exz, eyz, fluid, rhe):
    """(shear rate, viscosity) of particle i from its strain rate: Eq. 14's shear rate, the
    yield stress of rheology.yield_model (constant, or Mohr-Coulomb on alpha_s and P:
    docs/paper_model.md 2), Eq. 15's regularised viscosity, Eq. 16's mixed viscosity, bounded
    by rheology.max_viscosity. The particle body of strain_rate_and_viscosity."""
    rate = shear_rate_from_strain_rate(g00, g11, g22, exy, exz, eyz)
    if rhe.yield_model == YIELD_CONSTANT:
        tau_y = rhe.yield_stress
    elif rhe.yield_model == YIELD_MOHR_COULOMB:
        tau_y = mohr_coulomb_yield_stress(fluid.sediment_fraction[i], fluid.pressure[i],
                                          rhe.cohesion, rhe.friction_coefficient)
    else:
        tau_y = 0.0
    mu = papanastasiou_viscosity(rate, tau_y, rhe.plastic_viscosity, rhe.regularisation)
    return rate, bounded_viscosity(mixed_viscosity(mu, fluid.sediment_fraction[i]),
                                   rhe.max_viscosity)


@njit(cache=True, inline="always")
def particle_viscous_state(i, fluid, pairs, box, prm, rhe):
    """Particle i's (shear rate, viscosity, stress xx, yy, zz, xy, xz, yz, spin xy, xz, yz)
    from the velocity gradient of Eq. 13 over its row of `pairs` (velocity_gradient_pair per
    pair; a boundary particle takes its ghost velocity): Eq. 14's shear rate and the viscosity
    of viscosity_of_strain, tau = 2 mu e (Eq. 8) and w = (grad v - grad v^T) / 2. The particle
    body of strain_rate_and_viscosity."""
    pos, vel, ghost_vel, kind = fluid.pos, fluid.vel, fluid.ghost_vel, fluid.kind
    mass, rho = fluid.mass, fluid.rho
    table, counts = pairs.table, pairs.counts
    vi0 = vel[i, 0] if kind[i] == FLUID else ghost_vel[i, 0]
    vi1 = vel[i, 1] if kind[i] == FLUID else ghost_vel[i, 1]
    vi2 = vel[i, 2] if kind[i] == FLUID else ghost_vel[i, 2]
    g00 = 0.0
    g01 = 0.0
    g02 = 0.0
    g10 = 0.0
    g11 = 0.0
    g12 = 0.0
    g20 = 0.0
    g21 = 0.0
    g22 = 0.0
    for k in range(counts[i]):
        j = table[i, k]
        rx, ry, rz, _, f = pair_gradient(pos, i, pos, j, box, prm)
        if f == 0.0:
            continue
        w0, w1, w2 = velocity_gradient_pair(j, vi0, vi1, vi2, f, vel, ghost_vel, kind, mass, rho)
        g00 += w0 * rx
        g01 += w0 * ry
        g02 += w0 * rz
        g10 += w1 * rx
        g11 += w1 * ry
        g12 += w1 * rz
        g20 += w2 * rx
        g21 += w2 * ry
        g22 += w2 * rz
    exy = 0.5 * (g01 + g10)
    exz = 0.5 * (g02 + g20)
    eyz = 0.5 * (g12 + g21)
    rate, mu = viscosity_of_strain(i, g00, g11, g22, exy, exz, eyz, fluid, rhe)
    return (rate, mu, 2.0 * mu * g00, 2.0 * mu * g11, 2.0 * mu * g22, 2.0 * mu * exy,
            2.0 * mu * exz, 2.0 * mu * eyz, 0.5 * (g01 - g10), 0.5 * (g02 - g20),
            0.5 * (g12 - g21))


@njit(cache=True, parallel=True)
def strain_rate_and_viscosity(fluid, pairs, box, prm, rhe):
    """Strain rate (Eq. 13), shear rate (Eq. 14), effective viscosity (Eq. 15 with the yield
    stress of docs/paper_model.md 2), mixed viscosity (Eq. 16), viscous stress tau = 2 mu e (Eq. 8)
    and the spin w = (grad v - grad v^T)/2, for fluid and boundary particles (the boundary uses
    its ghost velocity). Writes the fluid's shear_rate, viscosity, stress and spin. The bodies:
    particle_viscous_state per particle, with velocity_gradient_pair per pair and
    viscosity_of_strain."""
    shear_rate = fluid.shear_rate  # one name per line: see fluid_rates
    viscosity = fluid.viscosity
    stress = fluid.stress
    spin = fluid.spin
    for i in prange(shear_rate.shape[0]):
        (rate, mu, sxx, syy, szz, sxy, sxz, syz, wxy, wxz,
         wyz) = particle_viscous_state(i, fluid, pairs, box, prm, rhe)
        shear_rate[i] = rate
        viscosity[i] = mu
        stress[i, 0] = sxx
        stress[i, 1] = syy
        stress[i, 2] = szz
        stress[i, 3] = sxy
        stress[i, 4] = sxz
        stress[i, 5] = syz
        spin[i, 0] = wxy
        spin[i, 1] = wxz
        spin[i, 2] = wyz


@njit(cache=True, inline="always")
def laminar_pair_acceleration(i, j, vx, vy, vz, rx, ry, rz, r2, f, m_j, rho_i, rho_j, fluid_j,
                              fluid, prm):
    """The laminar viscous acceleration particle i takes from neighbour j (v_ij = (vx, vy, vz),
    m_j and rho_j as the pair sums take them): the Morris term, the double summation of the
    stress tensor, or both (`sph.viscous_operator`, docs/model.md). At a boundary neighbour the
    Morris term takes its ghost velocity and mu_j = mu_i."""
    vel = fluid.vel
    h = prm.h
    ax = 0.0
    ay = 0.0
    az = 0.0
    if prm.viscous_operator == MORRIS or prm.viscous_operator == STRESS:
        mu_i = fluid.viscosity[i]
        if fluid_j:
            mu_j = fluid.viscosity[j]
            wx = vx
            wy = vy
            wz = vz
        else:
            mu_j = mu_i
            wx = vel[i, 0] - fluid.ghost_vel[j, 0]
            wy = vel[i, 1] - fluid.ghost_vel[j, 1]
            wz = vel[i, 2] - fluid.ghost_vel[j, 2]
        if prm.pair_viscosity == PAIR_VISCOSITY_HARMONIC:
            mu_ij = harmonic_mean_viscosity(mu_i, mu_j)
        else:
            mu_ij = arithmetic_mean_viscosity(mu_i, mu_j)
        lv = laminar_viscosity_morris(m_j, mu_ij, rho_i, rho_j, r2, h, f)
        ax += lv * wx
        ay += lv * wy
        az += lv * wz
    if prm.viscous_operator == STRESS or prm.viscous_operator == STRESS_DOUBLE_SUM:
        # Eq. 5 with sigma = -P I + tau (Eq. 7): m_j (T_i/rho_i^2 + T_j/rho_j^2) . grad W, with
        # T = tau (double sum) or T = mu grad v^T = tau/2 - mu w (the part Morris leaves)
        stress = fluid.stress
        ci = 1.0 / (rho_i * rho_i)
        cj = 1.0 / (rho_j * rho_j)
        sxx = stress[i, 0] * ci + stress[j, 0] * cj
        syy = stress[i, 1] * ci + stress[j, 1] * cj
        szz = stress[i, 2] * ci + stress[j, 2] * cj
        sxy = stress[i, 3] * ci + stress[j, 3] * cj
        sxz = stress[i, 4] * ci + stress[j, 4] * cj
        syz = stress[i, 5] * ci + stress[j, 5] * cj
        wxy = 0.0
        wxz = 0.0
        wyz = 0.0
        if prm.viscous_operator == STRESS:
            sxx *= 0.5
            syy *= 0.5
            szz *= 0.5
            sxy *= 0.5
            sxz *= 0.5
            syz *= 0.5
            mci = fluid.viscosity[i] * ci
            mcj = fluid.viscosity[j] * cj
            spin = fluid.spin
            wxy = spin[i, 0] * mci + spin[j, 0] * mcj
            wxz = spin[i, 1] * mci + spin[j, 1] * mcj
            wyz = spin[i, 2] * mci + spin[j, 2] * mcj
        mf = m_j * f
        ax += mf * (sxx * rx + (sxy - wxy) * ry + (sxz - wxz) * rz)
        ay += mf * ((sxy + wxy) * rx + syy * ry + (syz - wyz) * rz)
        az += mf * ((sxz + wxz) * rx + (syz + wyz) * ry + szz * rz)
    return ax, ay, az


@njit(cache=True, inline="always")
def fluid_pair_rates(i, j, rx, ry, rz, r2, f, fluid, prm):
    """The rates particle i takes from its neighbour j (fluid or boundary) at x_i - x_j = r,
    |r|^2 = r2, with f = F_ij of the kernel gradient: (d rho/dt, the pressure acceleration,
    the whole acceleration less gravity) by continuity (Eq. 4) with density diffusion, the
    pressure term of Eq. 5, the artificial viscosity, and the laminar viscosity in the Morris or
    the stress-tensor form (Eqs. 5, 7, 8). The pair body of fluid_rates, which a backend's loop
    calls once per pair. In the averaged form (docs/model.md) rho is the superficial density
    eps rho throughout, a boundary neighbour enters as water at its eps
    (laws.pair_mass_and_density), and the density diffusion acts on the intrinsic densities;
    with eps = 1 these are the plain terms."""
    vel, rho, mass, kind = fluid.vel, fluid.rho, fluid.mass, fluid.kind
    porosity = fluid.porosity
    h = prm.h
    c0 = prm.sound_speed
    rho_i = rho[i]
    m_j, rho_j = pair_mass_and_density(mass[j], rho[j], porosity[j], kind[j])
    vx = vel[i, 0] - vel[j, 0]
    vy = vel[i, 1] - vel[j, 1]
    vz = vel[i, 2] - vel[j, 2]
    vdotr = vx * rx + vy * ry + vz * rz
    dr = continuity_term(m_j, vdotr, f)
    fluid_j = kind[j] == FLUID
    if prm.diffusion_form != DIFFUSION_NONE:
        # evaluated at every pair and kept between fluid particles only: a select, where a
        # branch on the neighbour's kind costs more than the term
        jump = 0.0
        if prm.diffusion_form == DIFFUSION_FOURTAKAS:
            jump = hydrostatic_density_jump(prm.rest_density, prm.stiffness_b, prm.eos_exponent,
                                            -(prm.gx * rx + prm.gy * ry + prm.gz * rz))
        eps_i = porosity[i]
        diffusion = eps_i * density_diffusion_term(prm.delta, h, c0, rho_i / eps_i,
                                                   intrinsic_density(rho_j, porosity[j], kind[j]),
                                                   jump, m_j / rho_j, f)
        dr += diffusion if fluid_j else 0.0
    if prm.pressure_form == PRESSURE_DENSITY_PRODUCT:
        p_j = fluid.pressure[j]
        if not fluid_j:
            p_j = wall_pair_pressure(fluid.pressure[i], p_j)
        s = pressure_term_density_product(m_j, fluid.pressure[i], rho_i, p_j, rho_j, f)
    else:
        p_j = fluid.pressure[j]
        if not fluid_j:
            p_j = wall_pair_pressure_squared(fluid.pressure[i], rho_i, p_j, rho_j)
        s = pressure_term(m_j, fluid.pressure[i], rho_i, p_j, rho_j, f)
    px = s * rx
    py = s * ry
    pz = s * rz
    if prm.artificial_alpha > 0.0:
        s += artificial_viscosity_term(m_j, prm.artificial_alpha, h, c0, rho_i, rho_j, vdotr,
                                       r2, f)
    ax = s * rx
    ay = s * ry
    az = s * rz
    lx, ly, lz = laminar_pair_acceleration(i, j, vx, vy, vz, rx, ry, rz, r2, f, m_j, rho_i,
                                           rho_j, fluid_j, fluid, prm)
    return dr, px, py, pz, ax + lx, ay + ly, az + lz


@njit(cache=True, inline="always")
def particle_rates(i, fluid, pairs, box, prm):
    """Fluid particle i's (d rho/dt, dv/dt x, y, z, and the pressure part of dv/dt times eps_i
    x, y, z): gravity plus fluid_pair_rates summed over its row of `pairs`. The particle body
    of fluid_rates."""
    pos = fluid.pos
    table, counts = pairs.table, pairs.counts
    ax = prm.gx
    ay = prm.gy
    az = prm.gz
    px = py = pz = 0.0
    dr = 0.0
    for k in range(counts[i]):
        j = table[i, k]
        rx, ry, rz, r2, f = pair_gradient(pos, i, pos, j, box, prm)
        if f == 0.0:
            continue
        d_rho, d_px, d_py, d_pz, d_ax, d_ay, d_az = fluid_pair_rates(i, j, rx, ry, rz, r2, f,
                                                                     fluid, prm)
        dr += d_rho
        px += d_px
        py += d_py
        pz += d_pz
        ax += d_ax
        ay += d_ay
        az += d_az
    eps_i = fluid.porosity[i]
    return dr, ax, ay, az, eps_i * px, eps_i * py, eps_i * pz


@Specialised
def fluid_rates(models, periodic):
    """d rho/dt (Eq. 4 plus density diffusion) and dv/dt (Eq. 5: pressure, artificial viscosity,
    laminar viscosity in the Morris or the stress-tensor form, gravity) of every fluid particle;
    pressure_acc keeps the pressure term alone times eps_i, -grad P / rho with the water's
    intrinsic density (the coupling's buoyancy). Writes the fluid's acc, drho and pressure_acc.
    The loop: each particle's rates are particle_rates, each pair's terms fluid_pair_rates; it
    is compiled for each set of model choices and periodic axes (sph/specialise.py) and called
    as fluid_rates(fluid, pairs, box, prm)."""

    @njit(cache=True, parallel=True)
    def fluid_rates_of(fluid, pairs, box, prm):
        # one name per line: the writes to drho were lost (Numba 0.68's parfor lowering) when
        # the four were taken in one tuple unpack, as in fluid_pressure
        kind = fluid.kind
        acc = fluid.acc
        drho = fluid.drho
        pressure_acc = fluid.pressure_acc
        for i in prange(kind.shape[0]):
            if kind[i] != FLUID:
                continue
            # inside the parallel body: what is set outside reaches it as a run-time argument
            chosen = with_models(prm, models)
            lengths = with_open_axes(box, periodic)
            dr, ax, ay, az, pax, pay, paz = particle_rates(i, fluid, pairs, lengths, chosen)
            acc[i, 0] = ax
            acc[i, 1] = ay
            acc[i, 2] = az
            pressure_acc[i, 0] = pax
            pressure_acc[i, 1] = pay
            pressure_acc[i, 2] = paz
            drho[i] = dr

    return fluid_rates_of


@njit(cache=True)
def shepard_probe(point, pos, rho, pressure, kind, box, prm):
    """Pressure at a point, extrapolated from the fluid like a wall particle (Adami Eq. 27):
    sum_j W (P_j + rho_j g.(x - x_j)) / sum_j W. Brute force over the fluid; a gauge, not a hot loop."""
    sum_w = 0.0
    sum_p = 0.0
    for j in range(pos.shape[0]):
        if kind[j] != FLUID:
            continue
        rx = minimum_image(point[0] - pos[j, 0], box[0])
        ry = minimum_image(point[1] - pos[j, 1], box[1])
        rz = minimum_image(point[2] - pos[j, 2], box[2])
        q = np.sqrt(rx * rx + ry * ry + rz * rz) / prm.h
        wk = kernel_value(prm.kernel_id, q, prm.alpha_d)
        if wk > 0.0:
            sum_w += wk
            sum_p += hydrostatic_extrapolation(pressure[j], rho[j],
                                               prm.gx * rx + prm.gy * ry + prm.gz * rz) * wk
    if sum_w == 0.0:
        return np.nan
    return sum_p / sum_w


@njit(cache=True, parallel=True)
def viscous_parts(fluid, pairs, box, prm, rows, artificial, laminar):
    """A gauge, not a step's loop: |dv/dt| of the artificial viscosity and of the laminar
    viscous term apart, for the particles `rows` (zero for a boundary particle; other entries
    are left as they are), from the state of the last rates evaluation (stress, viscosity and
    ghost velocities as that pass left them)."""
    pos, vel, rho, mass, kind = fluid.pos, fluid.vel, fluid.rho, fluid.mass, fluid.kind
    porosity = fluid.porosity
    table, counts = pairs.table, pairs.counts
    h = prm.h
    for n in prange(rows.shape[0]):
        i = rows[n]
        artificial[i] = 0.0
        laminar[i] = 0.0
        if kind[i] != FLUID:
            continue
        avx = avy = avz = 0.0
        lvx = lvy = lvz = 0.0
        for k in range(counts[i]):
            j = table[i, k]
            rx, ry, rz, r2, f = pair_gradient(pos, i, pos, j, box, prm)
            if f == 0.0:
                continue
            m_j, rho_j = pair_mass_and_density(mass[j], rho[j], porosity[j], kind[j])
            vx = vel[i, 0] - vel[j, 0]
            vy = vel[i, 1] - vel[j, 1]
            vz = vel[i, 2] - vel[j, 2]
            s = artificial_viscosity_term(m_j, prm.artificial_alpha, h, prm.sound_speed, rho[i],
                                          rho_j, vx * rx + vy * ry + vz * rz, r2, f)
            avx += s * rx
            avy += s * ry
            avz += s * rz
            lx, ly, lz = laminar_pair_acceleration(i, j, vx, vy, vz, rx, ry, rz, r2, f, m_j,
                                                   rho[i], rho_j, kind[j] == FLUID, fluid, prm)
            lvx += lx
            lvy += ly
            lvz += lz
        artificial[i] = np.sqrt(avx * avx + avy * avy + avz * avz)
        laminar[i] = np.sqrt(lvx * lvx + lvy * lvy + lvz * lvz)

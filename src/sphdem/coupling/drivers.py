"""Loops of the fluid-grain coupling (the laws are in laws.py and sph/kernels.py).

Grain-side sums gather over each grain's fluid neighbours in parallel. Fluid-side sums (the
reaction of Newton's third law and the suspended fraction) scatter from the grains; they run
serially, because two grains may write to the same fluid particle. Only fluid particles within
the support 2h take part; boundary particles never do.
"""
import math

import numpy as np
from numba import get_thread_id, njit, prange

from ..compiled import PerChoice
from ..neighbors import (ADJACENT_CELLS, adjacent_cell, cell_coordinate, separation,
                         with_open_axes)
from ..sph.kernels import SUPPORT, kernel_cell_integral, kernel_value
from ..sph.pairs import pair_gradient, pair_weight
from ..sph.specialise import model_key, with_models
from ..sph.laws import laminar_viscosity_morris
from ..sph.rheology import mixed_viscosity
from ..state import BED_WALL, FLUID, FREE_GRAIN
from .bed import surface_top
from .drag import drag_exchange
from .laws import (POROSITY_MIXTURE, displaced_water_relief, drag_relaxation_time,
                   fluid_inertia_per_grain_volume, grain_at_rest, grain_mobilised,
                   grain_slow_in_bed, local_porosity, mixture_porosity, suspended_fraction,
                   water_gradient_share)

#: a pivot below this share of the largest one makes the linear pressure fit singular
FIT_PIVOT_TOLERANCE = 1e-9
#: weight of the hydrostatic prior in the pressure fit, against a full support's weight (1):
#: negligible for a grain well inside the water (it shifts the fitted gradient by ~0.3%), it
#: holds the fit of a grain that sees only a few fluid particles at the edge of its support
HYDROSTATIC_PRIOR_WEIGHT = 1e-3
#: scatters from the grains run as this many chunks in parallel, each into its own partial
#: sums (a fixed count, not the thread count, so that the sums do not depend on the threads)
SCATTER_CHUNKS = 8


@njit(cache=True, inline="always")
def chunk_start(chunk, count):
    """The first of the rows 0..count-1 that scatter chunk `chunk` of SCATTER_CHUNKS takes
    (chunk = SCATTER_CHUNKS gives count): fixed runs, whatever the thread count."""
    return chunk * count // SCATTER_CHUNKS


@njit(cache=True)
def _solve_in_place(a, b, n):
    """Gauss elimination with partial pivoting on the n x n system a x = b (b becomes x);
    returns False when a pivot falls below FIT_PIVOT_TOLERANCE of the largest diagonal."""
    scale = 0.0
    for r in range(n):
        scale = max(scale, abs(a[r, r]))
    if scale == 0.0:
        return False
    for c in range(n):
        p = c
        for r in range(c + 1, n):
            if abs(a[r, c]) > abs(a[p, c]):
                p = r
        if abs(a[p, c]) < FIT_PIVOT_TOLERANCE * scale:
            return False
        if p != c:
            for k in range(n):
                a[c, k], a[p, k] = a[p, k], a[c, k]
            b[c], b[p] = b[p], b[c]
        for r in range(c + 1, n):
            f = a[r, c] / a[c, c]
            for k in range(c, n):
                a[r, k] -= f * a[c, k]
            b[r] -= f * b[c]
    for c in range(n - 1, -1, -1):
        s = b[c]
        for k in range(c + 1, n):
            s -= a[c, k] * b[k]
        b[c] = s / a[c, c]
    return True


def fields_choices(active, gpos, fluid, flaplacian, pairs, box, prm, cprm, fields, scratch):
    """The key of grain_fluid_fields: the fluid's model fields and periodic axes, the
    dimension, and the coupling's switches that decide which sums the loop takes."""
    return model_key(prm, box) + (cprm.dim == 3, bool(cprm.viscous_term),
                                  bool(cprm.bed_shelter), cprm.suspension_viscosity > 0.0)


@njit(cache=True, inline="always")
def fields_switches(cprm):
    """The switches that decide which sums grain_fields_at takes (3D, Eq. 34, sheltering, the
    suspension's viscosity), read from cprm: a loop compiled per choice passes them as its
    constants instead (fields_choices)."""
    return (cprm.dim == 3, cprm.viscous_term != 0, cprm.bed_shelter != 0,
            cprm.suspension_viscosity > 0.0)


@njit(cache=True, inline="always")
def grain_fields_at(n, k, gpos, fluid, flaplacian, pairs, box, prm, cprm, switches, weights,
                    fit):
    """The fields at grain k = active[n] from its fluid neighbours, row n of `pairs`: the grain
    body of grain_fluid_fields, which says what the sums are. Returns (fluid neighbours, sum W V,
    u_bar x, y, z, rho_bar, mu_bar, eps_bar, grad P x, y, z, lap(u) x, y, z, -grad P / rho x, y,
    z) (store_fields stores them) and writes row n of `weights` (fields.pair_weight).
    switches: fields_switches; fit: (a, b), a 4 x 4 matrix and a 4-vector for the
    pressure fit's normal equations (the caller's scratch)."""
    three_d, viscous, bed_at_rest, suspension = switches
    fpos, fvel, frho, fmass, fkind = fluid.pos, fluid.vel, fluid.rho, fluid.mass, fluid.kind
    fpressure, fviscosity, fpressure_acc = fluid.pressure, fluid.viscosity, fluid.pressure_acc
    fporosity, fsediment = fluid.porosity, fluid.sediment_fraction
    table, counts = pairs.table, pairs.counts
    h = prm.h
    n_fit = 4 if three_d else 3
    # the fit's normal equations in scalars (registers, not the scratch rows); their
    # (1, 1) entry and right-hand side's first entry are s_w and s_p
    a_x = a_z = a_y = a_xx = a_xz = a_xy = a_zz = a_zy = a_yy = 0.0
    b_x = b_z = b_y = 0.0
    s_w = 0.0
    svx = svy = svz = 0.0
    slx = sly = slz = 0.0
    sax = say = saz = 0.0
    s_rho = 0.0
    s_mu = 0.0
    s_eps = 0.0
    s_p = 0.0
    found = 0
    s_bed = 0.0
    for m in range(counts[n]):
        i = table[n, m]
        if fkind[i] != FLUID:
            weights[n, m] = 0.0
            if bed_at_rest and fkind[i] == BED_WALL:
                s_bed += pair_weight(fpos, i, gpos, k, box, prm)[3] * (fmass[i] / frho[i])
            continue
        d0, d1, d2, wk = pair_weight(fpos, i, gpos, k, box, prm)
        weights[n, m] = wk
        if wk == 0.0:
            continue
        w = wk * fmass[i] / frho[i]
        found += 1
        s_w += w
        svx += w * fvel[i, 0]
        svz += w * fvel[i, 2]
        sax += w * fpressure_acc[i, 0]
        saz += w * fpressure_acc[i, 2]
        if viscous:
            slx += w * flaplacian[i, 0]
            slz += w * flaplacian[i, 2]
        s_rho += w * frho[i] / fporosity[i]  # the water's intrinsic density
        s_eps += w * fporosity[i]
        if suspension:
            s_mu += w * mixed_viscosity(cprm.suspension_viscosity, fsediment[i])
        else:
            s_mu += w * fviscosity[i]
        w_p = w * fpressure[i]
        s_p += w_p
        # the fit in units of h keeps the normal matrix well scaled
        x = d0 / h
        z = d2 / h
        a_x += w * x
        a_z += w * z
        a_xx += w * x * x
        a_xz += w * x * z
        a_zz += w * z * z
        b_x += w_p * x
        b_z += w_p * z
        if three_d:  # in 2D every y is zero
            y = d1 / h
            svy += w * fvel[i, 1]
            say += w * fpressure_acc[i, 1]
            if viscous:
                sly += w * flaplacian[i, 1]
            a_y += w * y
            a_xy += w * x * y
            a_zy += w * z * y
            a_yy += w * y * y
            b_y += w_p * y
    if s_w <= 0.0:
        return (found, s_w, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                0.0)
    rho_k = s_rho / s_w
    a, b = fit
    a[0, 0] = s_w
    a[0, 1] = a[1, 0] = a_x
    a[0, 2] = a[2, 0] = a_z
    a[0, 3] = a[3, 0] = a_y
    a[1, 1] = a_xx
    a[1, 2] = a[2, 1] = a_xz
    a[1, 3] = a[3, 1] = a_xy
    a[2, 2] = a_zz
    a[2, 3] = a[3, 2] = a_zy
    a[3, 3] = a_yy
    b[0] = s_p
    b[1] = b_x
    b[2] = b_z
    b[3] = b_y
    gravity = (prm.gx, prm.gz, prm.gy)  # in the order of the fit's slots
    for slot in range(1, n_fit):
        a[slot, slot] += HYDROSTATIC_PRIOR_WEIGHT
        b[slot] += HYDROSTATIC_PRIOR_WEIGHT * rho_k * gravity[slot - 1] * h
    gx = gy = gz = 0.0
    if found >= n_fit and _solve_in_place(a, b, n_fit):
        gx = b[1] / h  # the slots are x, z, y (2D fits x and z only)
        gz = b[2] / h
        if three_d:
            gy = b[3] / h
    else:
        p_k = s_p / s_w  # too few or collinear neighbours: the plain difference form
        for m in range(counts[n]):
            i = table[n, m]
            if fkind[i] != FLUID:
                continue
            r0, r1, r2, _, f = pair_gradient(gpos, k, fpos, i, box, prm)
            g = fmass[i] / frho[i] * (fpressure[i] - p_k) * f
            gx -= g * r0
            gy -= g * r1
            gz -= g * r2
    return (found, s_w, svx / (s_w + s_bed), svy / (s_w + s_bed), svz / (s_w + s_bed), rho_k,
            s_mu / s_w, s_eps / s_w, gx, gy, gz, slx / s_w, sly / s_w, slz / s_w, sax / s_w,
            say / s_w, saz / s_w)


@njit(cache=True, inline="always")
def store_fields(n, fields, values):
    """Row n of the fields' bundle from grain_fields_at's values (a device kernel's store; the
    CPU loop stores them itself, outside its bundle: _grain_fluid_fields says why)."""
    (found, s_w, ux, uy, uz, rho, mu, eps, gx, gy, gz, lx, ly, lz, ax, ay, az) = values
    fields.fluid_neighbours[n] = found
    fields.fluid_sum[n] = s_w
    fields.rho_bar[n] = rho
    fields.mu_bar[n] = mu
    fields.eps_bar[n] = eps
    store_vector(fields.u_bar, n, ux, uy, uz)
    store_vector(fields.grad_p, n, gx, gy, gz)
    store_vector(fields.laplacian_u, n, lx, ly, lz)
    store_vector(fields.pressure_acc, n, ax, ay, az)


@njit(cache=True, inline="always")
def store_vector(rows, n, x, y, z):
    """Row n of a (rows, 3) array."""
    rows[n, 0] = x
    rows[n, 1] = y
    rows[n, 2] = z


def _grain_fluid_fields(models, periodic, three_d, viscous, bed_at_rest, suspension):
    """At each grain k = active[n], into row n of the fields, from the fluid particles i within 2h
    (weights W_ki V_i, V_i = m_i/rho_i; row n of table/counts lists them, with boundary ones):
    sum_i W_ki V_i, the averaged velocity u_bar (Eq. 30), density and mixed viscosity (the
    fluid's viscosity field, or with cprm.suspension_viscosity = mu0 > 0 Eq. 16 on mu0 at each
    particle's alpha_s: the suspension without the Bingham yield part), the pressure gradient of
    a weighted linear least-squares fit P ~ P_k + G.(x_i - x_k) (exact for a linear field, also
    where the support is cut by the bed or a free surface), and the Shepard average of the
    fluid's eps (eps_bar, the averaged model's porosity at the grain), of the fluid's velocity
    Laplacian `flaplacian` (Eq. 34; zero with cprm.viscous_term off, which is the term's only
    use) and of its pressure acceleration `fpressure_acc` (-grad P / rho by the fluid's own
    operator). With `bed_at_rest`, the bed's boundary particles (BED_WALL) count in u_bar as
    fluid at rest: u_bar = sum_fluid u_i W V_i / (sum_fluid W V_i + sum_bed W V_j), the velocity
    of the water and of the bed the water sees as solid (docs/model.md, sheltering). The fit
    carries a weak prior G = rho_bar g (HYDROSTATIC_PRIOR_WEIGHT), so that a grain seen by a
    handful of fluid particles at the edge of its support gets the hydrostatic gradient, not an
    extrapolation of their pressure noise. scratch: (threads, 5, 4), one fit system per thread
    (allocating one per grain costs more than the fit). fields: GrainFluidFields, written;
    pairs: the grain->fluid table; `bed_at_rest` is cprm.bed_shelter; fields.pair_weight keeps
    each fluid pair's W_ki (0 for boundary ones) for the scatters of the same update. Compiled
    per fields_choices (compiled.PerChoice): in 2D the y sums, without Eq. 34 the Laplacian's,
    fall away."""

    @njit(cache=True, parallel=True)
    def grain_fluid_fields_of(active, gpos, fluid, flaplacian, pairs, box, prm, cprm, fields,
                              scratch):
        # the written arrays one name per line, outside the parallel body: written through
        # the bundle inside it, the writes were lost (Numba 0.68's parfor lowering)
        weights = fields.pair_weight
        fluid_neighbours = fields.fluid_neighbours
        fluid_sum = fields.fluid_sum
        rho_bar = fields.rho_bar
        mu_bar = fields.mu_bar
        eps_bar = fields.eps_bar
        u_bar = fields.u_bar
        grad_p = fields.grad_p
        laplacian_u = fields.laplacian_u
        pressure_acc_bar = fields.pressure_acc
        if weights.shape[0] < active.shape[0] or weights.shape[1] < pairs.table.shape[1]:
            raise ValueError("fields.pair_weight must have the grain->fluid table's shape")
        for n in prange(active.shape[0]):
            # inside the parallel body: what is set outside reaches it as a run-time argument
            chosen = with_models(prm, models)
            lengths = with_open_axes(box, periodic)
            work = scratch[get_thread_id()]
            (found, s_w, ux, uy, uz, rho, mu, eps, gx, gy, gz, lx, ly, lz, ax, ay,
             az) = grain_fields_at(n, active[n], gpos, fluid, flaplacian, pairs, lengths, chosen,
                                   cprm, (three_d, viscous, bed_at_rest, suspension), weights,
                                   (work[:4], work[4]))
            fluid_neighbours[n] = found
            fluid_sum[n] = s_w
            rho_bar[n] = rho
            mu_bar[n] = mu
            eps_bar[n] = eps
            u_bar[n, 0] = ux
            u_bar[n, 1] = uy
            u_bar[n, 2] = uz
            grad_p[n, 0] = gx
            grad_p[n, 1] = gy
            grad_p[n, 2] = gz
            laplacian_u[n, 0] = lx
            laplacian_u[n, 1] = ly
            laplacian_u[n, 2] = lz
            pressure_acc_bar[n, 0] = ax
            pressure_acc_bar[n, 1] = ay
            pressure_acc_bar[n, 2] = az

    return grain_fluid_fields_of


grain_fluid_fields = PerChoice(_grain_fluid_fields, fields_choices)


@njit(cache=True, inline="always")
def particle_velocity_laplacian(i, fluid, pairs, box, prm):
    """lap(u) at fluid particle i (x, y, z): the particle body of fluid_velocity_laplacian,
    which says what the sum is."""
    pos, vel, ghost_vel, rho, mass, kind = (fluid.pos, fluid.vel, fluid.ghost_vel, fluid.rho,
                                            fluid.mass, fluid.kind)
    table, counts = pairs.table, pairs.counts
    lx = ly = lz = 0.0
    rho_i = rho[i]
    for m in range(counts[i]):
        j = table[i, m]
        r0, r1, r2, dist2, f = pair_gradient(pos, i, pos, j, box, prm)
        if f == 0.0:
            continue
        c = laminar_viscosity_morris(mass[j], rho_i, rho_i, rho[j], dist2, prm.h, f)
        other = vel if kind[j] == FLUID else ghost_vel
        lx += c * (vel[i, 0] - other[j, 0])
        ly += c * (vel[i, 1] - other[j, 1])
        lz += c * (vel[i, 2] - other[j, 2])
    return lx, ly, lz


@njit(cache=True, parallel=True)
def fluid_velocity_laplacian(fluid, pairs, box, prm, laplacian):
    """lap(u) at every fluid particle by the Morris form sum_j 2 V_j F_ij (u_i - u_j) (the
    laminar law of sph/laws.py with mu = rho_i), boundary neighbours with their no-slip ghost
    velocity; zero at boundary particles. Interpolated to the grains for Eq. 34 (a Morris sum
    centred on a grain would need the fluid velocity at the grain, which a Shepard average only
    gives to O(h^2), an O(1) error in the Laplacian). The body: particle_velocity_laplacian."""
    kind = fluid.kind
    for i in prange(kind.shape[0]):
        lx = ly = lz = 0.0
        if kind[i] == FLUID:
            lx, ly, lz = particle_velocity_laplacian(i, fluid, pairs, box, prm)
        laplacian[i, 0] = lx
        laplacian[i, 1] = ly
        laplacian[i, 2] = lz


@njit(cache=True)
def exposed_grains(active, fluid_neighbours, exposed):
    """exposed[k]: grain k = active[n] has a fluid particle within 2h (fluid_neighbours[n] > 0,
    of grain_fluid_fields); False for every other grain."""
    exposed[:] = False
    for n in range(active.shape[0]):
        exposed[active[n]] = fluid_neighbours[n] > 0


@njit(cache=True, inline="always")
def grain_returns_force(k, exposed, kind, gpos, surface):
    """Whether grain k hands its fluid force back to the fluid: exposed, free, and its centre
    above the bed surface (returning_grains' grain body)."""
    return (exposed[k] and kind[k] == FREE_GRAIN
            and gpos[k, 2] > surface_top(gpos[k, 0], gpos[k, 1], surface))


@njit(cache=True, parallel=True)
def returning_grains(active, exposed, kind, gpos, surface, returns):
    """returns[k]: grain k = active[n] hands its fluid force back to the fluid (Coupling.
    returns_to_fluid): exposed, free, and its centre above the bed surface (coupling/bed.
    surface_top; bed.NO_SURFACE: every point is above it); False for every other grain."""
    for k in prange(returns.shape[0]):
        returns[k] = False
    for n in prange(active.shape[0]):
        k = active[n]
        returns[k] = grain_returns_force(k, exposed, kind, gpos, surface)


@njit(cache=True, inline="always")
def row_has_fluid(k, table, counts, fkind):
    """Row k of the grain->fluid table holds a fluid particle (not only boundary particles):
    the row body of grains_near_fluid."""
    for m in range(counts[k]):
        if fkind[table[k, m]] == FLUID:
            return True
    return False


@njit(cache=True, parallel=True)
def grains_near_fluid(table, counts, fkind):
    """True for the rows of the grain->fluid table that hold a fluid particle (within 2h plus
    the skin)."""
    near = np.zeros(counts.shape[0], dtype=np.bool_)
    for k in prange(counts.shape[0]):
        near[k] = row_has_fluid(k, table, counts, fkind)
    return near


@njit(cache=True, inline="always")
def grain_solid_sum(k, gpos, fluid_side_volume, cells, prm):
    """sum_l W_kl V_l over every other grain l within 2h of grain k, by a walk of the cells
    around it (the grain body of grain_solid_sums)."""
    order, cell_start, origin, cell_size, shape, box = (
        cells.order, cells.cell_start, cells.origin, cells.cell_size, cells.shape,
        cells.box_length)
    h = prm.h
    reach2 = (SUPPORT * h) ** 2  # most candidates of the cell walk lie beyond 2h: no sqrt
    cx = cell_coordinate(gpos[k, 0], origin[0], cell_size, shape[0], box[0])
    cy = cell_coordinate(gpos[k, 1], origin[1], cell_size, shape[1], box[1])
    cz = cell_coordinate(gpos[k, 2], origin[2], cell_size, shape[2], box[2])
    total = 0.0
    for offset in range(ADJACENT_CELLS):
        cell = adjacent_cell(cx, cy, cz, offset, shape, box)
        if cell < 0:
            continue
        for s in range(cell_start[cell], cell_start[cell + 1]):
            j = order[s]
            if j == k:
                continue
            r0, r1, r2 = separation(gpos, k, gpos, j, box)
            r2_sum = r0 * r0 + r1 * r1 + r2 * r2
            if r2_sum >= reach2:
                continue
            q = math.sqrt(r2_sum) / h
            if q < SUPPORT:
                total += kernel_value(prm.kernel_id, q, prm.alpha_d) * fluid_side_volume[j]
    return total


@njit(cache=True, parallel=True)
def grain_solid_sums(gpos, fluid_side_volume, needed, cells, prm, grain_sum):
    """grain_solid_sum for the grains marked `needed` (0 for the others); the grains are
    sorted on cells no smaller than 2h (cells: neighbors.SortedCells, its box lengths the
    periodic ones). The grain itself is left out: a lone grain then sees eps = 1 and the drag
    reduces to the single-sphere law, and in a uniform suspension the sum estimates phi without
    a bias of W(0) V_k."""
    for k in prange(gpos.shape[0]):
        grain_sum[k] = grain_solid_sum(k, gpos, fluid_side_volume, cells, prm) if needed[k] \
            else 0.0


@njit(cache=True, inline="always")
def grain_force_at(n, k, grains, gvolume, fields, grain_sum, cprm, drag):
    """The fluid's force on grain k = active[n]: (eps, slip, F x, y, z, its buoyancy part x, y,
    z, the drag relaxation time (inf: none)). The grain body of grain_fluid_forces, which says
    what the force is; drag: the closure's code (drag.DRAG_CODES)."""
    if cprm.porosity_form == POROSITY_MIXTURE:
        eps = max(fields.eps_bar[n], cprm.porosity_floor)
    else:
        eps = local_porosity(grain_sum[k], cprm.porosity_floor)
    fluid_sum = fields.fluid_sum[n]
    if fluid_sum <= 0.0:
        return eps, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, math.inf
    u_bar, grad_p, pressure_acc_bar = fields.u_bar, fields.grad_p, fields.pressure_acc
    rho_bar = fields.rho_bar[n]
    mu_bar = fields.mu_bar[n]
    gvel = grains.vel
    volume = gvolume[k]
    sx = u_bar[n, 0] - gvel[k, 0]
    sy = u_bar[n, 1] - gvel[k, 1]
    sz = u_bar[n, 2] - gvel[k, 2]
    slip = math.sqrt(sx * sx + sy * sy + sz * sz)
    mu_drag = mu_bar if cprm.drag_viscosity <= 0.0 else cprm.drag_viscosity
    zeta = drag_exchange(drag, eps, slip, 2.0 * grains.radius[k], rho_bar, mu_drag)
    fx = volume * zeta * sx
    fy = volume * zeta * sy
    fz = volume * zeta * sz
    lighter = min(grains.mass[k] / volume, rho_bar)
    if cprm.porosity_form == POROSITY_MIXTURE and eps < 1.0:
        lighter = min(lighter, fluid_inertia_per_grain_volume(rho_bar, eps))
    bx = by = bz = 0.0
    if cprm.buoyancy:
        share = water_gradient_share(cprm.buoyancy_mode, fluid_sum)
        incompressible = (1.0 - share) * volume * cprm.rest_density / rho_bar
        displaced = share * volume * cprm.rest_density
        bx = displaced * pressure_acc_bar[n, 0] - incompressible * grad_p[n, 0]
        by = displaced * pressure_acc_bar[n, 1] - incompressible * grad_p[n, 1]
        bz = displaced * pressure_acc_bar[n, 2] - incompressible * grad_p[n, 2]
        fx += bx
        fy += by
        fz += bz
    if cprm.viscous_term:
        laplacian_u = fields.laplacian_u
        fx += volume * mu_bar * laplacian_u[n, 0]
        fy += volume * mu_bar * laplacian_u[n, 1]
        fz += volume * mu_bar * laplacian_u[n, 2]
    return eps, slip, fx, fy, fz, bx, by, bz, drag_relaxation_time(lighter, zeta)


@njit(cache=True, inline="always")
def store_grain_force(k, out, eps, slip, fx, fy, fz, bx, by, bz):
    """Row k of the forces' bundle (grain_force_at's values)."""
    out.porosity[k] = eps
    out.slip[k] = slip
    out.force[k, 0] = fx
    out.force[k, 1] = fy
    out.force[k, 2] = fz
    out.buoyancy[k, 0] = bx
    out.buoyancy[k, 1] = by
    out.buoyancy[k, 2] = bz


def forces_choices(active, grains, gvolume, fields, grain_sum, cprm, out):
    """The key of grain_fluid_forces: the drag closure's code."""
    return (cprm.drag,)


def _grain_fluid_forces(drag):
    """F_k = F_d + F_b (+ the viscous term): F_d = V_k zeta (u_bar - u_k), zeta by the drag
    closure of cprm.drag (drag.DRAG_CODES; Gidaspow's is Eqs. 28-32),
    F_b = -V_k (rho0 / rho_bar) grad P (Eq. 33 without the share of the weakly compressible
    water's artificial compression, which would lift a grain as dense as water: docs/model.md),
    grad P / rho_bar from the linear fit, from the water's own pressure acceleration
    -grad P / rho averaged at the grain, or a blend of the two by how full of water the
    support is (buoyancy_mode, laws.water_gradient_share),
    F_v = V_k mu_bar lap(u) (Eq. 34, switchable). The drag takes mu_bar (Eq. 31: the mixture's
    or the suspension's, grain_fluid_fields) or, with cprm.drag_viscosity > 0, that viscosity
    (the water's own). The porosity is Eq. 30's kernel sum
    (laws.local_porosity) or, in the averaged model, the water's eps field at the grain
    (fields.eps_bar, cprm.porosity_form). No fluid in the support: no fluid force
    (grains outside `active` keep zero). The fields from the fluid (fluid_sum to laplacian_u)
    have one row per active grain: row n is grain active[n]. Fixed grains get theirs too (the
    force on an obstacle); they just do not move. porosity[k], slip_speed[k] (= |u_bar - u_k|) and
    buoyancy_force[k] are kept for the outputs; returns the shortest drag relaxation time,
    min(rho_s, rho_f) / zeta (averaged model: also rho_f eps / (1 - eps) / zeta, the pore
    water's), for the step. out: GrainFluidForces, written; the switches and
    constants come from cprm (CouplingParams). Compiled for each drag closure it meets
    (compiled.PerChoice): drag.py says why the law is not an argument."""
    @njit(cache=True, parallel=True)
    def grain_fluid_forces_of(active, grains, gvolume, fields, grain_sum, cprm, out):
        # the written arrays one name per line, outside the parallel body: written through
        # the bundle inside it, the writes were lost (Numba 0.68's parfor lowering)
        porosity = out.porosity
        slip_speed = out.slip
        buoyancy_force = out.buoyancy
        force = out.force
        shortest = math.inf
        for n in prange(active.shape[0]):
            k = active[n]
            eps, slip, fx, fy, fz, bx, by, bz, relaxation = grain_force_at(
                n, k, grains, gvolume, fields, grain_sum, cprm, drag)
            porosity[k] = eps
            slip_speed[k] = slip
            force[k, 0] = fx
            force[k, 1] = fy
            force[k, 2] = fz
            buoyancy_force[k, 0] = bx
            buoyancy_force[k, 1] = by
            buoyancy_force[k, 2] = bz
            shortest = min(shortest, relaxation)
        return shortest

    return grain_fluid_forces_of


grain_fluid_forces = PerChoice(_grain_fluid_forces, forces_choices)


@njit(cache=True, inline="always")
def grain_reaction(n, k, force, gvolume, returns, fields, prm, cprm):
    """(sends, -F x, y, z): whether grain k = active[n] hands its force back to the fluid, and
    the force the fluid receives from it (spread_reaction says which)."""
    if not returns[k] or fields.fluid_sum[n] <= 0.0:
        return False, 0.0, 0.0, 0.0
    fx, fy, fz = force[k, 0], force[k, 1], force[k, 2]
    if cprm.displaced_weight:
        fx, fy, fz = displaced_water_relief(fx, fy, fz, prm.rest_density, gvolume[k],
                                            prm.gx, prm.gy, prm.gz)
    return True, -fx, -fy, -fz


@njit(cache=True, inline="always")
def reaction_share(weight, rho_i, fluid_sum, cprm):
    """W V_i / (sum W V) / m_i = W / rho_i / sum W V: fluid particle i's acceleration per unit
    of the force a grain hands back (per unit depth in 2D: times fluid_side_scale)."""
    return weight / rho_i / fluid_sum * cprm.fluid_side_scale


@njit(cache=True, parallel=True)
def spread_reaction(active, force, gvolume, returns, fluid, pairs, fields, prm, cprm, fluid_acc):
    """Newton's third law (docs/paper_model.md 4.6): fluid particle i receives
    -F_k W_ki V_i / sum W V of each grain k = active[n] (its neighbours in row n of table) with
    returns[k] (in 2D the force is per unit depth: fluid_side_scale = 1/t); W_ki and sum W V
    are fields.pair_weight and fields.fluid_sum of grain_fluid_fields (the same sum over the
    same neighbours, at the same positions). With `displaced_weight`, the water the grain
    displaces is taken off the water's weight: the fluid receives -(F_k + rho0 V_k g) instead
    (docs/model.md). The grains scatter in SCATTER_CHUNKS runs in parallel, each into its own
    partial sums, added in chunk order (the same sums whatever the thread count). fluid_acc is
    overwritten. displaced_weight and fluid_side_scale come from cprm. The bodies:
    grain_reaction and reaction_share."""
    frho = fluid.rho
    table, counts = pairs.table, pairs.counts
    fluid_sum, weights = fields.fluid_sum, fields.pair_weight
    n_sph = fluid_acc.shape[0]
    partial = np.zeros((SCATTER_CHUNKS, n_sph, 3))
    n_active = active.shape[0]
    for chunk in prange(SCATTER_CHUNKS):
        for n in range(chunk_start(chunk, n_active), chunk_start(chunk + 1, n_active)):
            sends, fx, fy, fz = grain_reaction(n, active[n], force, gvolume, returns, fields,
                                               prm, cprm)
            if not sends:
                continue
            for m in range(counts[n]):
                wk = weights[n, m]
                if wk == 0.0:  # a boundary particle, or beyond 2h
                    continue
                i = table[n, m]
                share = reaction_share(wk, frho[i], fluid_sum[n], cprm)
                partial[chunk, i, 0] += fx * share
                partial[chunk, i, 1] += fy * share
                partial[chunk, i, 2] += fz * share
    for i in prange(n_sph):
        for ax in range(3):
            total = 0.0
            for chunk in range(SCATTER_CHUNKS):
                total += partial[chunk, i, ax]
            fluid_acc[i, ax] = total


@njit(cache=True, parallel=True)
def grain_volume_near_fluid(active, fluid_side_volume, mobilised, pairs, fields, all_volume,
                            mobilised_volume):
    """Scatter: for every fluid particle, the volume of all grains and of the mobilised grains
    (k = active[n], neighbours in row n of table) whose centre lies within its support 2h
    (fields.pair_weight > 0, from grain_fluid_fields at the same positions): the numerator and
    part of the denominator of Eq. 17. The grains are split into SCATTER_CHUNKS runs, each
    scattered in parallel into its own partial sums, which are then added in chunk order: the
    same sums whatever the thread count."""
    table, counts = pairs.table, pairs.counts
    weights = fields.pair_weight
    n_fluid = all_volume.shape[0]
    partial = np.zeros((SCATTER_CHUNKS, 2, n_fluid))
    n_active = active.shape[0]
    for chunk in prange(SCATTER_CHUNKS):
        for n in range(chunk_start(chunk, n_active), chunk_start(chunk + 1, n_active)):
            k = active[n]
            for m in range(counts[n]):
                if weights[n, m] == 0.0:  # a boundary particle, or beyond 2h
                    continue
                i = table[n, m]
                partial[chunk, 0, i] += fluid_side_volume[k]
                if mobilised[k]:
                    partial[chunk, 1, i] += fluid_side_volume[k]
    for i in prange(n_fluid):
        total = 0.0
        moving = 0.0
        for chunk in range(SCATTER_CHUNKS):
            total += partial[chunk, 0, i]
            moving += partial[chunk, 1, i]
        all_volume[i] = total
        mobilised_volume[i] = moving


@njit(cache=True, parallel=True)
def grains_at_rest(kind, contact_count, sliding_count, at_rest):
    """laws.grain_at_rest of every grain, into at_rest."""
    for k in prange(kind.shape[0]):
        at_rest[k] = grain_at_rest(kind[k] == FREE_GRAIN, contact_count[k], sliding_count[k])


@njit(cache=True, inline="always")
def grain_slow_at(k, kind, contact_count, vel, rest_speed):
    """laws.grain_slow_in_bed of grain k at its speed |v| (slow_grains' grain body)."""
    speed = math.sqrt(vel[k, 0] * vel[k, 0] + vel[k, 1] * vel[k, 1] + vel[k, 2] * vel[k, 2])
    return grain_slow_in_bed(kind[k] == FREE_GRAIN, contact_count[k], speed, rest_speed)


@njit(cache=True, parallel=True)
def slow_grains(kind, contact_count, vel, rest_speed, out):
    """grain_slow_at of every grain, into out."""
    for k in prange(kind.shape[0]):
        out[k] = grain_slow_at(k, kind, contact_count, vel, rest_speed)


@njit(cache=True, inline="always")
def grain_mobilised_at(k, exposed, kind, contact_count, sliding_count, vel, rule,
                       mobilised_speed):
    """laws.grain_mobilised of grain k at its speed |v| (mobilised_grains' grain body)."""
    speed = math.sqrt(vel[k, 0] * vel[k, 0] + vel[k, 1] * vel[k, 1] + vel[k, 2] * vel[k, 2])
    return grain_mobilised(exposed[k], kind[k] == FREE_GRAIN, contact_count[k],
                           sliding_count[k], speed, rule, mobilised_speed)


@njit(cache=True, parallel=True)
def mobilised_grains(exposed, kind, contact_count, sliding_count, vel, rule, mobilised_speed,
                     mobilised):
    """laws.grain_mobilised of every grain (rule: laws.MOBILISED_SLIDING / _MOVING), into
    mobilised."""
    for k in prange(kind.shape[0]):
        mobilised[k] = grain_mobilised_at(k, exposed, kind, contact_count, sliding_count, vel,
                                          rule, mobilised_speed)


@njit(cache=True, inline="always")
def _distance(gpos, k, fpos, i, box):
    r0, r1, r2 = separation(gpos, k, fpos, i, box)
    return math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)


@njit(cache=True, inline="always")
def particle_suspended_fraction(i, fluid, pairs, box, prm, grain_volume, mobilised_volume):
    """alpha_s at fluid particle i: the particle body of suspended_fraction_field."""
    pos, rho, mass, kind = fluid.pos, fluid.rho, fluid.mass, fluid.kind
    table, counts = pairs.table, pairs.counts
    reach = SUPPORT * prm.h
    total = mass[i] / rho[i] + grain_volume[i]
    for m in range(counts[i]):
        j = table[i, m]
        if kind[j] != FLUID or _distance(pos, i, pos, j, box) >= reach:
            continue
        total += mass[j] / rho[j]
    return suspended_fraction(mobilised_volume[i], total)


@njit(cache=True, parallel=True)
def suspended_fraction_field(fluid, pairs, box, prm, grain_volume, mobilised_volume, alpha):
    """alpha_s of Eq. 17 at every fluid particle: the mobilised grain volume within 2h over the
    volume of every fluid particle (itself included) and grain within 2h. Boundary particles
    are not part of the mixture and do not count (alpha = 0 there). The body:
    particle_suspended_fraction."""
    kind = fluid.kind
    for i in prange(kind.shape[0]):
        alpha[i] = 0.0
        if kind[i] == FLUID:
            alpha[i] = particle_suspended_fraction(i, fluid, pairs, box, prm, grain_volume,
                                                   mobilised_volume)


@njit(cache=True, inline="always")
def solid_share(fpos, i, gpos, k, box, prm, fluid_side_volume):
    """W_ik V_k: grain k's volume in fluid particle i's support (fluid_porosity's sum)."""
    return pair_weight(fpos, i, gpos, k, box, prm)[3] * fluid_side_volume[k]


@njit(cache=True, inline="always")
def particle_porosity(i, solid, fluid, pairs, box, prm, cprm, dim):
    """eps at fluid particle i from the grains' volume `solid` = sum_k W_ik V_k in its support
    (laws.mixture_porosity over the part of the support that is not wall): the particle body
    of fluid_porosity, which says why the walls' share is integrated over their cells."""
    fpos, fmass, fkind = fluid.pos, fluid.mass, fluid.kind
    table, counts = pairs.table, pairs.counts
    walls = 0.0
    for m in range(counts[i]):
        j = table[i, m]
        if fkind[j] == FLUID:
            continue
        # the kernel integrated over the wall particle's cell, not sampled at its centre: a
        # sampled share is a few % of a support off at h ~ dx, and the error, which changes as
        # the water moves along the wall, is eps's
        side = (fmass[j] / prm.rest_density) ** (1.0 / dim)
        rx, ry, rz = separation(fpos, i, fpos, j, box)
        walls += kernel_cell_integral(prm.kernel_id, rx, ry, rz, side, dim, prm.alpha_d, prm.h)
    return mixture_porosity(solid, 1.0 - walls, cprm.porosity_floor)


@njit(cache=True, inline="always")
def wall_porosity(w, fluid, pairs, box, prm):
    """eps at boundary particle w: it stands for the water next to it, the Shepard average of
    the fluid's eps (the wall's own kernel sums are cut by the wall itself); 1 with no fluid
    in reach."""
    fpos, frho, fmass, fkind, eps = fluid.pos, fluid.rho, fluid.mass, fluid.kind, fluid.porosity
    table, counts = pairs.table, pairs.counts
    s_w = 0.0
    s_eps = 0.0
    for m in range(counts[w]):
        j = table[w, m]
        if fkind[j] != FLUID:
            continue
        wk = pair_weight(fpos, w, fpos, j, box, prm)[3]
        if wk > 0.0:
            weight = wk * fmass[j] / frho[j]
            s_w += weight
            s_eps += weight * eps[j]
    return s_eps / s_w if s_w > 0.0 else 1.0


def porosity_choices(active, gpos, fluid_side_volume, fluid, grain_pairs, fluid_pairs, box, prm,
                     cprm):
    """The key of fluid_porosity: the fluid's model fields, the periodic axes, 2D or 3D."""
    return model_key(prm, box) + (cprm.dim,)


def _fluid_porosity(models, periodic, dim):
    """eps at every SPH particle (fluid and boundary) for the averaged model:
    eps_i = 1 - sum_k W_ik V_k / (1 - sum_w int_w W) (laws.mixture_porosity): the grains'
    volume (the grains k = active[n], row n of grain_pairs, scattered onto the particles in
    SCATTER_CHUNKS partial sums added in chunk order: the same sums whatever the thread count)
    over the part of the support that is not wall, the kernel integrated over each boundary
    particle's cell of volume m_w / rho0 (sph/kernels.kernel_cell_integral). That part depends
    on the walls alone: a share taken from the fluid particles' own volumes would make eps grow
    as the water compresses, and below eps = 0.5 the intrinsic density rho/eps then falls as
    the water is squeezed (docs/model.md: an instability found that way). A boundary particle
    takes the Shepard average of its fluid neighbours' eps. Writes fluid.porosity. Compiled per
    porosity_choices (compiled.PerChoice). The bodies: solid_share (a pair's), particle_porosity
    and wall_porosity."""

    @njit(cache=True, parallel=True)
    def fluid_porosity_of(active, gpos, fluid_side_volume, fluid, grain_pairs, fluid_pairs, box,
                          prm, cprm):
        fpos = fluid.pos  # one name per line: see sph/drivers.fluid_pressure
        fkind = fluid.kind
        eps = fluid.porosity
        n_sph = fpos.shape[0]
        partial = np.zeros((SCATTER_CHUNKS, n_sph))
        n_active = active.shape[0]
        for chunk in prange(SCATTER_CHUNKS):
            chosen = with_models(prm, models)  # constants inside the parallel body
            lengths = with_open_axes(box, periodic)
            for n in range(chunk_start(chunk, n_active), chunk_start(chunk + 1, n_active)):
                k = active[n]
                for m in range(grain_pairs.counts[n]):
                    i = grain_pairs.table[n, m]
                    partial[chunk, i] += solid_share(fpos, i, gpos, k, lengths, chosen,
                                                     fluid_side_volume)
        for i in prange(n_sph):
            if fkind[i] != FLUID:
                continue
            chosen = with_models(prm, models)  # constants inside the parallel body
            lengths = with_open_axes(box, periodic)
            solid = 0.0
            for chunk in range(SCATTER_CHUNKS):
                solid += partial[chunk, i]
            eps[i] = particle_porosity(i, solid, fluid, fluid_pairs, lengths, chosen, cprm, dim)
        for w in prange(n_sph):
            if fkind[w] == FLUID:
                continue
            chosen = with_models(prm, models)
            lengths = with_open_axes(box, periodic)
            eps[w] = wall_porosity(w, fluid, fluid_pairs, lengths, chosen)

    return fluid_porosity_of


fluid_porosity = PerChoice(_fluid_porosity, porosity_choices)

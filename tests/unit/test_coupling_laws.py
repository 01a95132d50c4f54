"""Unit checks of the coupling's laws and loops against exact values (issue 4)."""
import math

import numpy as np
import pytest

from sphdem.coupling.drivers import (grain_fluid_fields, grain_solid_sums, grain_volume_near_fluid,
                                     suspended_fraction_field)
from sphdem.coupling.laws import (BLEND_HALF_WIDTH, GIDASPOW_SWITCH, drag_coefficient, ergun_exchange,
                                  gidaspow_exchange, local_porosity, wen_yu_exchange)
from sphdem.neighbors import NeighborTable, cell_ids, counting_sort, make_grid
from sphdem.sph.kernels import CUBIC_SPLINE, kernel_normalisation, kernel_value
from sphdem.sph.params import SphParams
from sphdem.sph.rheology import MIXTURE_FRACTION_LIMIT, mixed_viscosity
from sphdem.state import FLUID

RHO, MU, D = 1000.0, 1.0e-3, 0.85e-3


def scratch():
    """The pressure fit's work space, one per thread."""
    import numba

    return np.zeros((numba.config.NUMBA_NUM_THREADS, 5, 4))


def params(h, dim, g=(0.0, 0.0, -9.81)):
    return SphParams(kernel_id=CUBIC_SPLINE, h=h, alpha_d=kernel_normalisation(CUBIC_SPLINE, h, dim),
                     rest_density=RHO, stiffness_b=1.0, eos_exponent=7.0, sound_speed=1.0,
                     background_pressure=0.0, diffusion_form=0, delta=0.0, artificial_alpha=0.0,
                     viscous_operator=1, gx=g[0], gy=g[1], gz=g[2])


def fluid_arrays(pos, vel=None, rho=None, mass=None, pressure=None, viscosity=None, kind=None,
                 pressure_acc=None, ghost_vel=None):
    """A FluidArrays bundle of these arrays, zeros (or rho0, mu) for the rest."""
    from sphdem.state import FluidArrays

    n = len(pos)
    zeros3 = np.zeros((n, 3))
    vel = zeros3.copy() if vel is None else vel
    return FluidArrays(
        pos=pos, vel=vel, ghost_vel=vel if ghost_vel is None else ghost_vel,
        rho=np.full(n, RHO) if rho is None else rho,
        mass=np.full(n, RHO) if mass is None else mass,
        kind=np.full(n, FLUID, np.int8) if kind is None else kind,
        pressure=np.zeros(n) if pressure is None else pressure,
        viscosity=np.full(n, MU) if viscosity is None else viscosity, shear_rate=np.zeros(n),
        stress=np.zeros((n, 6)), sediment_fraction=np.zeros(n), acc=zeros3.copy(),
        drho=np.zeros(n), pressure_acc=zeros3.copy() if pressure_acc is None else pressure_acc,
        porosity=np.ones(n), coupling_acc=zeros3.copy(), spin=zeros3.copy())


def coupling_record(dim, bed_shelter=0, suspension_viscosity=0.0, viscous_term=0):
    from sphdem.coupling.drag import drag_code
    from sphdem.coupling.laws import BUOYANCY_AUTO, POROSITY_KERNEL
    from sphdem.case.records import CouplingParams

    return CouplingParams(dim=dim, buoyancy=1, buoyancy_mode=BUOYANCY_AUTO,
                          viscous_term=viscous_term,
                          porosity_floor=0.2, rest_density=RHO, displaced_weight=1,
                          fluid_side_scale=1.0, bed_shelter=bed_shelter,
                          porosity_form=POROSITY_KERNEL, drag_viscosity=0.0,
                          suspension_viscosity=suspension_viscosity,
                          drag=drag_code("gidaspow"))


def grain_fields(n, capacity):
    from sphdem.coupling.params import GrainFluidFields

    return GrainFluidFields(np.zeros(n), np.zeros((n, 3)), np.zeros(n), np.zeros(n),
                            np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)),
                            np.zeros(n, np.int32), np.ones(n), np.zeros((n, capacity)))


@pytest.mark.parametrize("reynolds", [0.1, 1.0, 10.0, 100.0, 999.0])
def test_lone_grain_drag_is_the_single_sphere_law(reynolds):
    """eps = 1: V zeta |du| = 1/2 rho Cd (pi d^2/4) |du|^2 with Cd of Schiller-Naumann."""
    slip = reynolds * MU / (RHO * D)
    volume = math.pi * D**3 / 6
    drag = volume * wen_yu_exchange(1.0, slip, D, RHO, MU) * slip
    expected = 0.5 * RHO * drag_coefficient(reynolds) * math.pi * D**2 / 4 * slip**2
    assert drag == pytest.approx(expected, rel=1e-12)
    assert gidaspow_exchange(1.0, slip, D, RHO, MU) == wen_yu_exchange(1.0, slip, D, RHO, MU)


def test_drag_coefficient_regimes():
    assert drag_coefficient(1.0) == pytest.approx(24.0 * 1.15)
    assert drag_coefficient(2000.0) == 0.42


@pytest.mark.parametrize("slip", [1e-4, 1e-2, 0.1, 1.0])
def test_drag_has_no_jump_across_the_switch(slip):
    """The bound of docs/model.md: across eps = 0.8, zeta changes by less than 1% for a porosity
    step of 1e-4 (a grain crossing the switch feels no jump), and far from it each branch holds."""
    eps = np.arange(0.70, 0.90, 1e-4)
    zeta = np.array([gidaspow_exchange(e, slip, D, RHO, MU) for e in eps])
    assert np.max(np.abs(np.diff(zeta)) / zeta[:-1]) < 0.01
    below, above = GIDASPOW_SWITCH - BLEND_HALF_WIDTH, GIDASPOW_SWITCH + BLEND_HALF_WIDTH
    assert gidaspow_exchange(below, slip, D, RHO, MU) == ergun_exchange(below, slip, D, RHO, MU)
    assert gidaspow_exchange(above, slip, D, RHO, MU) == wen_yu_exchange(above, slip, D, RHO, MU)


def test_mixed_viscosity_at_the_switch():
    """Eq. 16: mu_mix = mu exp(2.5 a / (1 - 39 a/64)) up to a = 0.3, mu above."""
    mu = 2.0e-3
    a = MIXTURE_FRACTION_LIMIT
    assert mixed_viscosity(mu, a) == pytest.approx(mu * math.exp(2.5 * a / (1 - 39 * a / 64)),
                                                   rel=1e-14)
    assert mixed_viscosity(mu, 0.1) == pytest.approx(mu * math.exp(0.25 / (1 - 3.9 / 64)), rel=1e-14)
    assert mixed_viscosity(mu, a + 1e-9) == mu
    assert mixed_viscosity(mu, 0.0) == mu


def _table(query, target, cutoff, dim):
    lo, hi = np.full(3, -1.0), np.full(3, 1.0)
    grid = make_grid(target, cutoff, lo, hi, np.zeros(3, bool), dim)
    ids = cell_ids(target, grid.origin, grid.cell_size, grid.shape, grid.box_length)
    order, start = counting_sort(ids, grid.count)
    table = NeighborTable()
    table.build(query, target, grid, order, start, cutoff, exclude_self=False)
    return table, grid, order, start


def test_suspended_fraction_of_a_hand_made_arrangement():
    """Eq. 17 at fluid particle 0: mobilised grain volume within 2h over the fluid and grain
    volume within 2h, counted by hand."""
    h, dim = 0.01, 2
    prm = params(h, dim)
    fluid = np.array([[0.0, 0, 0], [0.012, 0, 0], [0.0, 0, 0.015], [0.05, 0, 0]])
    rho = np.full(4, RHO)
    mass = np.array([0.1, 0.12, 0.09, 0.1])  # volumes 1e-4, 1.2e-4, 0.9e-4 m^2 (per unit depth)
    grains = np.array([[0.005, 0, 0.0], [0.0, 0, -0.019], [0.0, 0, 0.021], [0.011, 0, 0.011]])
    grain_volume = np.array([2e-6, 3e-6, 5e-6, 7e-6])
    mobilised = np.array([True, False, True, True])
    kind = np.full(4, FLUID, dtype=np.int8)
    gf, *_ = _table(grains, fluid, 2 * h, dim)
    ff, *_ = _table(fluid, fluid, 2 * h, dim)
    # the fluid's own table must not hold the particle itself
    ff_table = ff.table.copy()
    ff_counts = ff.counts.copy()
    for i in range(4):
        row = [j for j in ff_table[i, :ff_counts[i]] if j != i]
        ff_counts[i] = len(row)
        ff_table[i, :len(row)] = row
    all_v, mob_v, alpha = np.zeros(4), np.zeros(4), np.zeros(4)
    from sphdem.neighbors import Pairs

    water = fluid_arrays(fluid, rho=rho, mass=mass, kind=kind)
    # the pair weights the scatter reads come from the fields pass at the same positions
    fields = grain_fields(len(grains), gf.capacity)
    grain_fluid_fields(np.arange(len(grains)), grains, water, np.zeros_like(fluid), gf.pairs(),
                       np.zeros(3), prm, coupling_record(dim), fields, scratch())
    grain_volume_near_fluid(np.arange(len(grains)), grain_volume, mobilised, gf.pairs(), fields,
                            all_v, mob_v)
    suspended_fraction_field(water, Pairs(ff_table, ff_counts), np.zeros(3), prm, all_v, mob_v,
                             alpha)
    # particle 0 reaches fluid 1 (0.012) and 2 (0.015) and grains 0, 1, 3 (0.019 < 0.02,
    # 0.0156); grain 2 at 0.021 is out; grain 1 is not mobilised
    fluid_v = (0.1 + 0.12 + 0.09) / RHO
    expected = (2e-6 + 7e-6) / (fluid_v + 2e-6 + 3e-6 + 7e-6)
    assert alpha[0] == pytest.approx(expected, rel=1e-14)
    assert alpha[3] == 0.0  # alone: no grain within 2h


def test_porosity_of_a_hexagonal_monolayer():
    """eps = 1 - sum_{l != k} W V_l / t at the centre of a hexagonal monolayer of touching
    spheres equals the brute-force sum, and comes near the monolayer's 1 - pi/(3 sqrt 3)."""
    d, dim = 1e-3, 2
    h = 3 * d
    prm = params(h, dim)
    rows = []
    for j in range(-12, 13):
        for i in range(-12, 13):
            rows.append([(i + 0.5 * (j % 2)) * d, 0.0, j * d * math.sqrt(3) / 2])
    pos = np.array(rows)
    volume = np.full(len(pos), math.pi * d**3 / 6 / d)  # per unit depth, slab t = d
    table, grid, order, start = _table(pos, pos, 2 * h, dim)
    grid = make_grid(pos, 2 * h, np.full(3, -1.0), np.full(3, 1.0), np.zeros(3, bool), dim)
    ids = cell_ids(pos, grid.origin, grid.cell_size, grid.shape, grid.box_length)
    order, start = counting_sort(ids, grid.count)
    sums = np.zeros(len(pos))
    grain_solid_sums(pos, volume, np.ones(len(pos), bool), grid.sorted_cells(order, start), prm,
                     sums)
    centre = int(np.argmin(np.linalg.norm(pos, axis=1)))
    r = np.linalg.norm(pos - pos[centre], axis=1)
    brute = sum(kernel_value(CUBIC_SPLINE, q, prm.alpha_d) * v
                for q, v in zip(r / h, volume) if 0 < q < 2)
    assert sums[centre] == pytest.approx(brute, rel=1e-12)
    eps = local_porosity(sums[centre], 0.2)
    assert eps == pytest.approx(1 - math.pi / (3 * math.sqrt(3)), abs=0.05)
    assert local_porosity(0.0, 0.2) == 1.0
    assert local_porosity(0.95, 0.2) == 0.2


@pytest.mark.parametrize("dim", [2, 3])
def test_pressure_fit_is_exact_for_the_hydrostatic_field_and_close_for_any_linear_one(dim):
    """The gradient at a grain from scattered fluid, also with the support cut in half (a grain
    at a bed): exact for P = P0 + rho g.x, within 1% for another linear field."""
    rng = np.random.default_rng(3)
    h = 0.01
    g = (0.0, 0.0, -9.81)
    prm = params(h, dim, g)
    n = 400 if dim == 2 else 3000
    pts = rng.uniform(-2.2 * h, 2.2 * h, (n, 3))
    if dim == 2:
        pts[:, 1] = 0.0
    pts = pts[pts[:, 2] > 0.0]  # only water above the grain, as at the bed
    grain = np.zeros((1, 3))
    volume = (4.4 * h) ** dim / n
    mass = np.full(len(pts), RHO * volume)
    rho = np.full(len(pts), RHO)
    kind = np.zeros(len(pts), np.int8)
    table, *_ = _table(grain, pts, 2 * h, dim)
    for gradient, tol in (((0.0, 0.0, -RHO * 9.81), 1e-9), ((300.0, 40.0, -7000.0), 0.01)):
        grad = np.array(gradient)
        if dim == 2:
            grad[1] = 0.0
        pressure = 500.0 + pts @ grad
        out = grain_fields(1, table.capacity)
        grain_fluid_fields(np.arange(1), grain,
                           fluid_arrays(pts, rho=rho, mass=mass, pressure=pressure, kind=kind),
                           np.zeros_like(pts), table.pairs(), np.zeros(3), prm,
                           coupling_record(dim), out, scratch())
        fitted = out.grad_p[0]
        assert np.linalg.norm(fitted - grad) <= tol * np.linalg.norm(grad)


def test_the_drag_viscosity_at_a_grain_is_the_mixture_or_the_suspension_by_hand():
    """mu_bar at a grain = sum W_ki V_i mu_i / sum W_ki V_i over the fluid within 2h, with mu_i
    the fluid's viscosity field (coupling.drag_viscosity = 'mixture', Bingham yield part
    included) or Eq. 16 on mu0 at alpha_s,i ('suspension'), both summed here by hand."""
    rng = np.random.default_rng(5)
    h, dim = 0.01, 2
    prm = params(h, dim)
    pts = rng.uniform(-2.2 * h, 2.2 * h, (300, 3))
    pts[:, 1] = 0.0
    n = len(pts)
    mass = rng.uniform(0.05, 0.15, n)
    viscosity = rng.uniform(1.0, 100.0, n)  # a yielding Bingham field, far above mu0
    alpha_s = rng.uniform(0.0, 0.35, n)
    grain = np.zeros((1, 3))
    table, *_ = _table(grain, pts, 2 * h, dim)
    q = np.linalg.norm(pts, axis=1) / h
    w = np.array([kernel_value(CUBIC_SPLINE, x, prm.alpha_d) for x in q]) * mass / RHO
    suspension = np.array([mixed_viscosity(MU, a) for a in alpha_s])
    for mu0, mu_i in ((0.0, viscosity), (MU, suspension)):
        fluid = fluid_arrays(pts, mass=mass, viscosity=viscosity)._replace(
            sediment_fraction=alpha_s)
        out = grain_fields(1, table.capacity)
        grain_fluid_fields(np.arange(1), grain, fluid, np.zeros_like(pts), table.pairs(),
                           np.zeros(3), prm, coupling_record(dim, suspension_viscosity=mu0), out,
                           scratch())
        assert out.mu_bar[0] == pytest.approx((w * mu_i).sum() / w.sum(), rel=1e-12)
    assert out.mu_bar[0] < 2.5 * MU  # the suspension's stays near the water's


def test_velocity_laplacian_of_a_quadratic_field_at_a_grain():
    """Eq. 34's lap(u) at a grain, for u_x = z^2 (lap = 2) on a square lattice in 2D: the Morris
    form at the fluid particles, Shepard-averaged to the grain, within 2%."""
    from sphdem.coupling.drivers import fluid_velocity_laplacian

    dx, dim = 1e-3, 2
    h = 1.3 * dx
    prm = params(h, dim)
    ax = (np.arange(-12, 12) + 0.5) * dx
    xx, zz = np.meshgrid(ax, ax, indexing="ij")
    pts = np.zeros((xx.size, 3))
    pts[:, 0], pts[:, 2] = xx.ravel(), zz.ravel()
    vel = np.zeros_like(pts)
    vel[:, 0] = pts[:, 2] ** 2
    rho = np.full(len(pts), RHO)
    mass = np.full(len(pts), RHO * dx * dx)
    kind = np.zeros(len(pts), np.int8)
    ff, *_ = _table(pts, pts, 2 * h, dim)
    table, counts = ff.table.copy(), ff.counts.copy()
    for i in range(len(pts)):  # no self-pairs in the fluid's own list
        row = [j for j in table[i, :counts[i]] if j != i]
        counts[i] = len(row)
        table[i, :len(row)] = row
    lap = np.zeros_like(pts)
    from sphdem.neighbors import Pairs

    water = fluid_arrays(pts, vel=vel, rho=rho, mass=mass, kind=kind)
    fluid_velocity_laplacian(water, Pairs(table, counts), np.zeros(3), prm, lap)
    grain = np.array([[0.2 * dx, 0.0, -0.3 * dx]])
    gf, *_ = _table(grain, pts, 2 * h, dim)
    out = grain_fields(1, gf.capacity)
    grain_fluid_fields(np.arange(1), grain, water, lap, gf.pairs(), np.zeros(3), prm,
                       coupling_record(dim, viscous_term=1), out, scratch())
    assert out.laplacian_u[0, 0] == pytest.approx(2.0, rel=0.02)
    assert abs(out.laplacian_u[0, 2]) < 1e-9
    # without Eq. 34 the loop is compiled without the Laplacian's sums: the field stays zero
    grain_fluid_fields(np.arange(1), grain, water, lap, gf.pairs(), np.zeros(3), prm,
                       coupling_record(dim), out, scratch())
    assert np.all(out.laplacian_u == 0.0)


def test_the_buoyancy_gradient_share_blends_by_how_full_of_water_the_support_is():
    """'auto' takes the water's own pressure acceleration in a full support, the fit in a cut
    one, and blends linearly between, without a jump."""
    from sphdem.coupling.laws import (BUOYANCY_AUTO, BUOYANCY_FIT, BUOYANCY_WATER,
                                      CUT_SUPPORT_SHARE, FULL_SUPPORT_SHARE, water_gradient_share)

    assert water_gradient_share(BUOYANCY_FIT, 1.0) == 0.0
    assert water_gradient_share(BUOYANCY_WATER, 0.3) == 1.0
    assert water_gradient_share(BUOYANCY_AUTO, 1.01) == 1.0
    assert water_gradient_share(BUOYANCY_AUTO, 0.5) == 0.0
    middle = 0.5 * (CUT_SUPPORT_SHARE + FULL_SUPPORT_SHARE)
    assert water_gradient_share(BUOYANCY_AUTO, middle) == pytest.approx(0.5, abs=1e-12)
    shares = [water_gradient_share(BUOYANCY_AUTO, s) for s in np.linspace(0.85, 1.0, 301)]
    assert np.max(np.abs(np.diff(shares))) < 0.02  # continuous


def test_a_grain_at_rest_in_still_water_hands_nothing_back_with_the_displaced_weight():
    """F_k = -rho0 V g (Archimedes) gives F_k + rho0 V g = 0; a settling grain hands back its
    submerged weight, (rho_s - rho0) V g, once its drag balances it."""
    from sphdem.coupling.laws import displaced_water_relief

    volume, g = math.pi * D**3 / 6, (0.0, 0.0, -9.81)
    archimedes = (0.0, 0.0, RHO * volume * 9.81)
    assert displaced_water_relief(*archimedes, RHO, volume, *g) == (0.0, 0.0, 0.0)
    weight_balanced = (0.0, 0.0, 2650.0 * volume * 9.81)  # buoyancy + drag at terminal speed
    back = displaced_water_relief(*weight_balanced, RHO, volume, *g)
    assert back[2] == pytest.approx((2650.0 - RHO) * volume * 9.81, rel=1e-14)


@pytest.mark.parametrize("body_force", ["gravity", "all"])
def test_wall_pressure_takes_the_waters_body_forces(body_force):
    """One wall particle, three water particles with a grains' reaction f (coupling_acc) and a
    superficial density eps rho0: with WALL_BODY_ALL the wall's pressure is the Shepard average
    of P_j + eps_j rho0 (g + f_j).(x_w - x_j) (the averaged water's balance at rest), with
    WALL_BODY_GRAVITY the paper's P_j + rho0 g.(x_w - x_j); each computed here by hand."""
    from sphdem.neighbors import Pairs
    from sphdem.sph.drivers import wall_state
    from sphdem.sph.params import WALL_BODY_ALL, WALL_BODY_GRAVITY
    from sphdem.state import WALL

    h = 0.012
    prm = params(h, 2)._replace(wall_body_force=WALL_BODY_ALL if body_force == "all"
                                else WALL_BODY_GRAVITY, stiffness_b=1e5)
    pos = np.array([[0.0, 0.0, 0.0], [0.006, 0.0, 0.004], [0.010, 0.0, -0.003],
                    [0.004, 0.0, 0.012]])
    kind = np.array([WALL, FLUID, FLUID, FLUID], dtype=np.int8)
    eps = np.array([1.0, 0.45, 0.5, 0.6])
    pressure = np.array([0.0, 400.0, 300.0, 250.0])
    water = fluid_arrays(pos, rho=RHO * eps, kind=kind, pressure=pressure)
    water.porosity[:] = eps
    water.coupling_acc[1:] = [[12.0, 0.0, -3.0], [-5.0, 0.0, 8.0], [2.0, 0.0, 1.0]]
    table = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]], dtype=np.int64)
    counts = np.full(4, 3, dtype=np.int64)
    wall_state(water, Pairs(table, counts), np.zeros(3), np.zeros((4, 3)), prm)
    g = np.array([0.0, 0.0, -9.81])
    weights = [kernel_value(CUBIC_SPLINE, np.linalg.norm(pos[j]) / h, prm.alpha_d)
               for j in (1, 2, 3)]
    if body_force == "all":
        shares = [pressure[j] + RHO * eps[j] * (g + water.coupling_acc[j]) @ (pos[0] - pos[j])
                  for j in (1, 2, 3)]
    else:
        shares = [pressure[j] + RHO * g @ (pos[0] - pos[j]) for j in (1, 2, 3)]
    expected = np.dot(weights, shares) / sum(weights)
    assert water.pressure[0] == pytest.approx(expected, rel=1e-12)


def test_bed_permeabilities_by_hand():
    """Ergun's and Carman's permeabilities and the Sauter diameter against hand values: eps 0.4,
    d 0.2 mm: k = 0.064 x 4e-8 / (150 x 0.36) = 4.7407e-11 m^2 (Ergun), / (180 x 0.36) =
    3.9506e-11 (Carman); radii 0.1 and 0.2 mm: d32 = 2 (1e-12 + 8e-12) / (1e-8 + 4e-8) = 0.36 mm."""
    from sphdem.coupling.laws import ergun_permeability, kozeny_carman_permeability, sauter_diameter

    assert ergun_permeability(0.4, 0.2e-3) == pytest.approx(4.7407407e-11, rel=1e-7)
    assert kozeny_carman_permeability(0.4, 0.2e-3) == pytest.approx(3.9506173e-11, rel=1e-7)
    assert sauter_diameter(np.array([0.1e-3, 0.2e-3])) == pytest.approx(0.36e-3, rel=1e-12)


@pytest.mark.parametrize("rule", ["sliding", "moving"])
def test_mobilised_grains_follow_the_rule_of_docs_model(rule):
    """The mobilisation loop against the rule written out with array operations on 2,000 random
    grains: mobilised = exposed and not at rest (fixed, or free with a contact and none
    sliding), and with 'moving' also without a contact or faster than mobilised_speed."""
    from sphdem.coupling.coupler import MOBILISATION_RULES
    from sphdem.coupling.drivers import grains_at_rest, mobilised_grains
    from sphdem.state import FIXED_GRAIN, FREE_GRAIN

    rng = np.random.default_rng(7)
    n, speed_limit = 2000, 0.02
    kind = rng.choice([FREE_GRAIN, FIXED_GRAIN], n, p=[0.8, 0.2]).astype(np.int8)
    contacts = rng.integers(0, 4, n).astype(np.int32)
    sliding = np.minimum(rng.integers(0, 2, n), contacts).astype(np.int32)
    vel = rng.normal(0.0, 0.02, (n, 3))
    exposed = rng.random(n) < 0.7
    free = kind == FREE_GRAIN
    at_rest = ~free | ((contacts > 0) & (sliding == 0))
    expected = exposed & ~at_rest
    if rule == "moving":
        expected &= (contacts == 0) | (np.linalg.norm(vel, axis=1) > speed_limit)
    got_rest = np.zeros(n, dtype=bool)
    grains_at_rest(kind, contacts, sliding, got_rest)
    got = np.zeros(n, dtype=bool)
    mobilised_grains(exposed, kind, contacts, sliding, vel, MOBILISATION_RULES[rule], speed_limit,
                     got)
    assert np.array_equal(got_rest, at_rest)
    assert np.array_equal(got, expected)
    assert 50 < got.sum() < n - 50  # both outcomes occur

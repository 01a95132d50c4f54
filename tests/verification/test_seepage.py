"""Issue 18, bar 2: a falling-head permeameter (the built-in `seepage` case, averaged coupling):
water drains through a fixed sand layer on a permeable floor, and the head's decay rate is
compared with Darcy's law with the layer's Ergun permeability, both written here from the
sources (Darcy 1856; Ergun 1952), not taken from the code. Marked `long` (6 min 20 s for
both tests, most of it the deposition of the layer's 3,076 grains of 0.2 mm, which the tests'
fresh bed cache repeats): not in the default run, so not in CI; `pytest -m long` runs it."""
import numpy as np
import pytest

from sphdem.case.coupled_schema import seepage_acceleration
from sphdem.case.schema import load_case
from sphdem.simulation import Simulation
from sphdem.analysis.coupled_gauges import seepage_gauges
from sphdem.state import FLUID
from test_averaged_coupling import ergun_pressure_gradient

WINDOW = (0.03, 0.06)  # s: after the start-up (the drag relaxes in 0.2 ms, sound crosses in 5 ms)


def layer_porosity_and_diameter(sim):
    """The layer's porosity 1 - sum V / (W t L') over the grains whose centres lie 2 d50 inside
    it (L' the window's height, t = d50 in 2D) and its Sauter mean diameter sum d^3 / sum d^2."""
    case = sim.case
    g = sim.grains.grains
    d50 = case.grains.diameter
    margin = 2.0 * d50
    top = case.geometry.bed_height - margin
    inside = (g.pos[:, 2] >= margin) & (g.pos[:, 2] < top)
    volume = case.geometry.column_width * (top - margin) * d50
    porosity = 1.0 - (4.0 / 3.0 * np.pi * g.radius[inside] ** 3).sum() / volume
    d = 2.0 * g.radius
    return porosity, (d**3).sum() / (d**2).sum()


def darcy_decay_rate(porosity, diameter, layer, viscosity, weight):
    """A falling head z_s over a layer of thickness L draining to a free outlet at its base:
    U = (k / mu) rho g z_s / L (Darcy, the head drop z_s over L) and dz_s/dt = -U, so z_s decays
    at the rate k rho g / (mu L), k = eps^3 d^2 / (150 (1 - eps)^2) (Ergun's viscous term)."""
    permeability = porosity**3 * diameter**2 / (150.0 * (1.0 - porosity) ** 2)
    return permeability * weight / (viscosity * layer)


def seepage_window(overrides, window, gauge):
    """The `seepage` case (with `overrides`) to the window's end: the simulation and the rows
    gauge(sim) of every step in the window (the benchmarks seepage_convergence.py and
    ergun_deposited_layer.py run it too)."""
    sim = Simulation(load_case("seepage", [*overrides, "output.progress=false"]))
    rows = []
    while sim.time < window[1]:
        sim.advance()
        if sim.time >= window[0]:
            rows.append(gauge(sim))
    return sim, np.array(rows)


def decay_row(sim):
    """(t, decay rate) of one step."""
    return sim.time, seepage_gauges(sim)["decay_rate"]


def drain(overrides=()):
    """The rows (t, decay rate) of bar 2's window."""
    return seepage_window(overrides, WINDOW, decay_row)


def expected_decay_rate(sim):
    """Darcy's decay rate with the Ergun permeability of the layer's porosity and diameter."""
    case = sim.case
    porosity, diameter = layer_porosity_and_diameter(sim)
    return darcy_decay_rate(porosity, diameter, case.geometry.bed_height, case.fluid.viscosity,
                            case.fluid.rest_density * abs(case.gravity.z))


@pytest.fixture(scope="module")
def permeameter():
    return drain()


@pytest.mark.long
def test_the_water_drains_through_the_layer_and_nothing_else(permeameter):
    """All the water that leaves goes out below the floor, through the layer: none drained by a
    patch, no wall-guard correction, and the layer's flow is downward and steady (spread of the
    decay rate over the window below 10% of its mean)."""
    sim, rows = permeameter
    assert sim.drained_count == 0 and sim.fluid_wall_corrections == 0
    p = sim.particles
    assert sim.outflow_count > 0 or (p.pos[p.kind == 0, 2] < 0.0).any()  # through the floor
    assert rows[:, 1].min() > 0.0
    assert np.ptp(rows[:, 1]) < 0.1 * rows[:, 1].mean()


@pytest.mark.long
def test_the_head_decays_at_darcys_rate_with_ergun_permeability(permeameter):
    """The decay rate U / z_s (= -d ln z_s / dt, the water being conserved) averaged over the
    window, against Darcy's k rho g / (mu L) with the layer's Ergun permeability: within 10%.
    At the case's dx = 0.4 mm (h = 2.6 d50, L / h = 23) measured +8.5%; the excess falls with
    h / L: +10.7% at dx = 0.625 mm, +6.7% at 1/3 mm (docs/validation.md, bar 2)."""
    sim, rows = permeameter
    assert rows[:, 1].mean() == pytest.approx(expected_decay_rate(sim), rel=0.10)


#: issue 18's bar 1 on the deposited layer (a random packing, eps 0.44): the water's extra
#: downward acceleration geometry.body_force that gives a particle Reynolds number rho d50 U / mu
#: of about 0.1 (an upward one: gravity alone gives 0.315), 1 and 10 through the 12 mm layer
#: under a 12 mm column
ERGUN_BODY_FORCES = {"Re0.1": -6.7, "Re1": 23.4, "Re10": 385.0}
#: the steady window of the fast seepage [s]
ERGUN_WINDOW = (0.01, 0.02)


def core_flow(sim):
    """The middle half of the layer: its water's superficial velocity down (sum m (-u_z) over
    rho0 A L'), the driving gradient dP/dz + rho0 (g + b) (the least-squares slope of its
    water's pressures, plus the body force's weight) and its water's mean eps."""
    case = sim.case
    p = sim.particles
    layer = case.geometry.bed_height
    z = p.pos[:, 2]
    core = (p.kind == FLUID) & (z > 0.25 * layer) & (z < 0.75 * layer)
    rho0 = case.fluid.rest_density
    superficial = -(p.mass[core] * p.vel[core, 2]).sum() / (rho0 * case.geometry.column_width
                                                             * 0.5 * layer)
    slope = np.polyfit(z[core], p.pressure[core], 1)[0]
    return superficial, slope + rho0 * seepage_acceleration(case), p.porosity[core].mean()


def core_porosity(sim):
    """The packing's porosity over the layer's middle half (as layer_porosity_and_diameter)."""
    case = sim.case
    g = sim.grains.grains
    layer = case.geometry.bed_height
    inside = (g.pos[:, 2] >= 0.25 * layer) & (g.pos[:, 2] < 0.75 * layer)
    volume = case.geometry.column_width * 0.5 * layer * case.grains.diameter
    return 1.0 - (4.0 / 3.0 * np.pi * g.radius[inside] ** 3).sum() / volume


def fast_seepage(body_force):
    """The rows (U, driving gradient, eps) of core_flow over ERGUN_WINDOW, with the water's
    extra acceleration."""
    return seepage_window([f"geometry.body_force={body_force}"], ERGUN_WINDOW, core_flow)


@pytest.mark.long
@pytest.mark.parametrize("label", ERGUN_BODY_FORCES)
def test_flow_through_the_deposited_layer_meets_ergun(label):
    """Bar 1 on a random packing: in the middle half of the deposited layer (eps 0.44), the
    driving gradient against the superficial velocity is Ergun's dP/L at U, the core's packing
    porosity and the layer's Sauter diameter, within 5%, over the window and over each of its
    halves (the flow is quasi-steady: at Re 0.1 the column's acoustic swing moves U by +-3%
    over the window, and the driving gradient with it); the water's eps there is the packing's
    within 0.02. Measured (session 28): Re 0.101, 1.063, 9.53; Ergun against the driving
    gradient -0.89%, -1.64%, -1.06% (docs/validation.md gives the halves); eps 0.4417-0.4425
    against the packing's 0.4415. About 20 s, 33 s and 124 s after the deposition (c0 =
    43 m/s at Re 10)."""
    sim, rows = fast_seepage(ERGUN_BODY_FORCES[label])
    porosity = core_porosity(sim)
    _, diameter = layer_porosity_and_diameter(sim)
    assert rows[:, 2].mean() == pytest.approx(porosity, abs=0.02)
    fluid = sim.case.fluid
    for part in (rows, *np.array_split(rows, 2)):
        superficial, driving, _ = part.mean(axis=0)
        expected = ergun_pressure_gradient(porosity, superficial, diameter, fluid.viscosity,
                                           fluid.rest_density)
        assert expected == pytest.approx(driving, rel=0.05), (label, superficial, driving)

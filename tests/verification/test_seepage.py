"""Issue 18, bar 2: a falling-head permeameter (the built-in `seepage` case, averaged coupling):
water drains through a fixed sand layer on a permeable floor, and the head's decay rate is
compared with Darcy's law with the layer's Ergun permeability, both written here from the
sources (Darcy 1856; Ergun 1952), not taken from the code. Marked `long` (6 min 20 s for
both tests, most of it the deposition of the layer's 3,076 grains of 0.2 mm, which the tests'
fresh bed cache repeats): not in the default run, so not in CI; `pytest -m long` runs it."""
import numpy as np
import pytest

from sphdem.case.schema import load_case
from sphdem.simulation import Simulation
from sphdem.analysis.coupled_gauges import seepage_gauges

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


def drain(overrides=()):
    """The `seepage` case (with `overrides`) to the window's end: the simulation and the rows
    (t, decay rate) of every step in the window (benchmarks/seepage_convergence.py runs it at
    other spacings)."""
    sim = Simulation(load_case("seepage", [*overrides, "output.progress=false"]))
    rows = []
    while sim.time < WINDOW[1]:
        sim.advance()
        if sim.time >= WINDOW[0]:
            rows.append((sim.time, seepage_gauges(sim)["decay_rate"]))
    return sim, np.array(rows)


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

"""The bi-viscous bound and the artificial/laminar viscosity gauge (issue 19, item 2).

The gauge `viscous_parts` is checked against the rates loop itself: the artificial part is the
difference of two rates evaluations that differ only in alpha, the laminar part the rates with
alpha = 0 (the pressure is zero at rest density and there is no gravity)."""
import numpy as np
import pytest

from sphdem.case.schema import load_case
from sphdem.simulation import Simulation
from sphdem.sph.rheology import bounded_viscosity
from sphdem.state import FLUID
from sphdem.step import evaluate_rates

MU = 1.0e-3
SPEED = 1.0e-3


def channel(alpha=0.0, rheology=None):
    dx = 0.5e-3
    case = load_case({
        "geometry": {"kind": "channel", "half_width": 0.005, "length": 32 * dx,
                     "depth": 10 * dx, "body_force": 1.0e-4},
        "fluid": {"viscosity": MU}, "gravity": {"z": 0.0}, "rheology": rheology or {},
        "sph": {"dx": dx, "artificial_viscosity": alpha}, "time": {"end": 1.0}})
    sim = Simulation(case)
    sim.rebuild_neighbours()
    return sim


def sheared(sim):
    """v = (U sin kx, 0, U sin kz): both approaching and receding pairs, and a Laplacian."""
    p = sim.particles
    fluid = p.kind == FLUID
    k = 2.0 * np.pi / sim.case.geometry.length
    x = p.pos[fluid]
    p.vel[fluid] = np.column_stack([SPEED * np.sin(k * x[:, 0]), 0 * x[:, 0],
                                    SPEED * np.sin(k * x[:, 2])])
    evaluate_rates(sim, 0.0)
    return fluid


def gauge(sim):
    p = sim.particles
    artificial = np.zeros(len(p))
    laminar = np.zeros(len(p))
    every = np.arange(len(p))
    sim.backend.viscous_parts(p.arrays(), sim.nbr.pairs(), sim.box, sim.sph_params, every,
                              artificial, laminar)
    return artificial, laminar


def test_bounded_viscosity_is_the_minimum_and_zero_means_none():
    assert bounded_viscosity(5.0, 2.0) == 2.0
    assert bounded_viscosity(1.0, 2.0) == 1.0
    assert bounded_viscosity(5.0, 0.0) == 5.0


def test_the_gauge_splits_the_rates_loop_into_artificial_and_laminar_parts():
    with_alpha = channel(alpha=0.5)
    without = channel(alpha=0.0)
    fluid = sheared(with_alpha)
    sheared(without)
    assert np.abs(with_alpha.particles.pressure[fluid]).max() == 0.0
    artificial, laminar = gauge(with_alpha)
    acc_with = with_alpha.particles.acc[fluid] - with_alpha.gravity
    acc_without = without.particles.acc[fluid] - without.gravity
    expected_artificial = np.linalg.norm(acc_with - acc_without, axis=1)
    expected_laminar = np.linalg.norm(acc_without, axis=1)
    scale = expected_laminar.max()
    assert expected_artificial.max() > 0.1 * scale  # the test sees both parts
    assert np.abs(artificial[fluid] - expected_artificial).max() < 1e-10 * scale
    assert np.abs(laminar[fluid] - expected_laminar).max() < 1e-10 * scale
    assert not artificial[~fluid].any() and not laminar[~fluid].any()


@pytest.mark.parametrize("bound", [None, 10.0])
def test_the_bound_caps_a_resting_bingham_fluid(bound):
    """At rest |g| = 0, so Eq. 15 gives mu0 + tau_y m; the bound holds it at mu_max."""
    tau_y, m = 1.0, 1000.0
    rheology = {"model": "bingham", "yield_stress_model": "constant", "yield_stress": tau_y,
                "regularisation": m}
    if bound is not None:
        rheology["max_viscosity"] = bound
    sim = channel(rheology=rheology)
    p = sim.particles
    p.vel[:] = 0.0
    evaluate_rates(sim, 0.0)
    fluid = p.kind == FLUID
    expected = MU + tau_y * m if bound is None else bound
    assert np.allclose(p.viscosity[fluid], expected, rtol=1e-12)


def test_the_near_bed_ratio_is_undefined_before_the_first_step_and_finite_after():
    """At t = 0 there is no neighbour list (the gauge must not read one); after a step of a
    coupled case with alpha > 0 the ratio is the gauge's sums over the fluid near the grains."""
    from sphdem.analysis.coupled_gauges import (artificial_to_laminar_near_grains,
                                                fluid_near_grains)
    case = load_case("settling-grain", ["sph.artificial_viscosity=0.1",
                                        "sph.viscous_operator=stress"])
    sim = Simulation(case)
    assert np.isnan(artificial_to_laminar_near_grains(sim))
    sim.advance()
    sim.advance()
    near = fluid_near_grains(sim)
    assert near.any()
    artificial, laminar = gauge(sim)
    ratio = artificial_to_laminar_near_grains(sim)
    assert ratio == pytest.approx(artificial[near].sum() / laminar[near].sum(), rel=1e-12)
    assert 0.0 < ratio < np.inf

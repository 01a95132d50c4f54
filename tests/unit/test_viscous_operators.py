"""The viscous operators on a prescribed velocity field against the analytic div(2 mu e) / rho.

Interior particles of the periodic channel (more than 2h from either wall) see a full support of
fluid at rest density, so P = 0 and acc - g is the viscous term alone."""
import numpy as np
import pytest

from sphdem.case.schema import load_case
from sphdem.simulation import Simulation
from sphdem.state import FLUID
from sphdem.step import evaluate_rates

MU = 1.0e-3
RHO = 1000.0
SPEED = 1.0e-3


def channel(operator, dim):
    dx = 0.5e-3
    case = load_case({
        "case": {"dim": dim},
        "geometry": {"kind": "channel", "half_width": 0.005, "length": 32 * dx,
                     "depth": 10 * dx, "body_force": 1.0e-4},
        "fluid": {"viscosity": MU}, "gravity": {"z": 0.0},
        "sph": {"dx": dx, "viscous_operator": operator}, "time": {"end": 1.0}})
    sim = Simulation(case)
    sim.rebuild_neighbours()
    return sim


def viscous_acceleration(sim, velocity):
    """acc - body force of the interior fluid particles for the field velocity(pos)."""
    p = sim.particles
    fluid = p.kind == FLUID
    p.vel[fluid] = velocity(p.pos[fluid])
    evaluate_rates(sim, 0.0)
    interior = fluid & (np.abs(p.pos[:, 2]) < 0.005 - 2.5 * sim.h)
    return p.pos[interior], p.acc[interior] - sim.gravity


def wave_number(sim):
    return 2.0 * np.pi / sim.case.geometry.length


@pytest.mark.parametrize("dim", [2, 3])
def test_the_stress_operator_takes_the_compressive_part_of_div_2_mu_e(dim):
    """v = (U sin kx, 0, 0): div(2 mu e)_x = 2 mu u'' = -2 mu U k^2 sin kx, twice the Laplacian
    mu u'' that the Morris form alone gives; the stress operator must give both halves. (The
    double summation reads 7.6% off in 2D here, 3.2% in 3D: its gain is the kernel's discrete
    moment squared, which a longer wave does not improve; docs/model.md.)"""
    exact_share = {"stress": 2.0, "morris": 1.0}
    for operator, share in exact_share.items():
        sim = channel(operator, dim)
        k = wave_number(sim)
        pos, acc = viscous_acceleration(
            sim, lambda x: np.column_stack([SPEED * np.sin(k * x[:, 0]), 0 * x[:, 0], 0 * x[:, 0]]))
        exact = -share * MU / RHO * SPEED * k * k * np.sin(k * pos[:, 0])
        error = np.abs(acc[:, 0] - exact).max() / np.abs(exact).max()
        assert error < 0.03, (operator, error)
        assert np.abs(acc[:, 1:]).max() < 0.01 * np.abs(exact).max()


@pytest.mark.parametrize("dim", [2, 3])
def test_the_stress_operator_gives_the_shear_laplacian(dim):
    """v = (U sin kz', 0, 0) across the channel's interior with k from the channel's length,
    sheared in z: div(2 mu e)_x = mu u_zz (the transposed part is zero), so the stress operator
    equals the Laplacian (the double summation reads it 15% off in 2D, 6.8% in 3D)."""
    for operator in ("stress", "morris"):
        sim = channel(operator, dim)
        k = wave_number(sim)
        pos, acc = viscous_acceleration(
            sim, lambda x: np.column_stack([SPEED * np.sin(k * x[:, 2]), 0 * x[:, 0], 0 * x[:, 0]]))
        exact = -MU / RHO * SPEED * k * k * np.sin(k * pos[:, 2])
        error = np.abs(acc[:, 0] - exact).max() / np.abs(exact).max()
        assert error < 0.03, (operator, error)

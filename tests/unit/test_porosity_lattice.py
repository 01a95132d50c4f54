"""The lattice form of the porosity's grain sums against the pair form (a brute-force oracle)."""
import math

import numpy as np
import pytest

from sphdem.coupling.drivers import grain_solid_sums
from sphdem.coupling.porosity_lattice import lattice_grain_sums
from sphdem.geometry import Domain
from sphdem.neighbors import cell_sort
from sphdem.sph.kernels import CUBIC_SPLINE, WENDLAND_C2, kernel_normalisation
from sphdem.sph.params import SphParams

D = 1e-3


def params(kernel_id, h, dim):
    return SphParams(kernel_id=kernel_id, h=h, alpha_d=kernel_normalisation(kernel_id, h, dim),
                     rest_density=1000.0, stiffness_b=1.0, eos_exponent=7.0, sound_speed=1.0,
                     background_pressure=0.0, diffusion_form=0, delta=0.0, artificial_alpha=0.0,
                     viscous_operator=1, gx=0.0, gy=0.0, gz=-9.81)


def monolayer(width, height, rng):
    """A jittered hexagonal monolayer of touching grains in the x-z plane, per unit depth."""
    rows = [[(i + 0.5 * (j % 2)) * D, 0.0, j * D * math.sqrt(3) / 2]
            for j in range(int(height / D)) for i in range(int(width / D))]
    pos = np.array(rows)
    pos[:, [0, 2]] += rng.uniform(-0.1 * D, 0.1 * D, (len(pos), 2))
    return pos, np.full(len(pos), math.pi * D**3 / 6 / D)


def both_sums(pos, volume, needed, kernel_id, h, dim, cells, lo, hi, periodic):
    prm = params(kernel_id, h, dim)
    grid, order, start = cell_sort(pos, 2 * h, lo, hi, periodic, dim)
    pairs = np.zeros(len(pos))
    grain_solid_sums(pos, volume, needed, grid.sorted_cells(order, start), prm, pairs)
    lattice = np.zeros(len(pos))
    lattice_grain_sums(pos, volume, needed, h / cells, prm, Domain(lo, hi, periodic, dim), lattice)
    return pairs, lattice


@pytest.mark.parametrize("kernel_id", [CUBIC_SPLINE, WENDLAND_C2])
@pytest.mark.parametrize("h_over_d, inside_tolerance", [(3, 2e-3), (8, 5e-4), (14, 5e-4)])
def test_lattice_sums_match_the_pair_sums_in_a_2d_bed(kernel_id, h_over_d, inside_tolerance):
    """At 8 nodes per h the porosity (1 - sum) differs from the pair form's by less than 0.003
    anywhere (the bed's edges included) and by 0.0005 inside the bed once h is many d (at
    h = 3 d the pair form still sees the packing's grain-scale pattern: 0.002); grains not
    marked `needed` get 0 from both."""
    rng = np.random.default_rng(h_over_d)
    h = h_over_d * D
    pos, volume = monolayer(max(0.1, 8 * h), 6 * h, rng)
    needed = rng.random(len(pos)) < 0.8
    lo, hi, periodic = np.full(3, -1.0), np.full(3, 1.0), np.zeros(3, bool)
    pairs, lattice = both_sums(pos, volume, needed, kernel_id, h, 2, 8, lo, hi, periodic)
    inside = np.all((pos[:, [0, 2]] - pos[:, [0, 2]].min(0) > 2 * h)
                    & (pos[:, [0, 2]].max(0) - pos[:, [0, 2]] > 2 * h), axis=1)
    assert inside[needed].sum() > 100
    assert pairs[needed & inside].mean() == pytest.approx(math.pi / (2 * math.sqrt(3)) * 2 / 3,
                                                          rel=0.06)  # the monolayer's 1 - eps
    assert np.abs(lattice - pairs)[needed].max() < 3e-3
    assert np.abs(lattice - pairs)[needed & inside].max() < inside_tolerance
    assert np.all(lattice[~needed] == 0.0)


def test_lattice_sums_match_the_pair_sums_in_3d_across_periodic_sides():
    """A jittered cubic packing, periodic along x and y: the sums agree to 0.003 everywhere,
    including next to the periodic sides (the lattice wraps as the minimum image does)."""
    rng = np.random.default_rng(5)
    h, n = 2 * D, 12
    axes = [np.arange(n) * D] * 2 + [np.arange(16) * D]
    pos = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3) + 0.5 * D
    pos += rng.uniform(-0.1 * D, 0.1 * D, pos.shape)
    volume = np.full(len(pos), math.pi * D**3 / 6)
    lo, hi = np.zeros(3), np.array([n * D, n * D, 1.0])
    periodic = np.array([True, True, False])
    pairs, lattice = both_sums(pos, volume, np.ones(len(pos), bool), CUBIC_SPLINE, h, 3, 8, lo,
                               hi, periodic)
    middle = (pos[:, 2] > 2 * h + 0.5 * D) & (pos[:, 2] < 16 * D - 2 * h - 0.5 * D)
    assert pairs[middle].mean() == pytest.approx(math.pi / 6, rel=0.06)
    assert np.abs(lattice - pairs).max() < 3e-3


def test_a_lone_grain_sees_no_other_grain_on_the_lattice():
    """The grain's own share is taken out exactly: alone, its sum is 0 (eps = 1)."""
    pos = np.array([[0.01234, 0.0, 0.0321]])
    h = 5 * D
    prm = params(CUBIC_SPLINE, h, 2)
    out = np.ones(1)
    lattice_grain_sums(pos, np.full(1, 5e-7), np.ones(1, bool), h / 8, prm,
                       Domain(np.full(3, -1.0), np.full(3, 1.0), np.zeros(3, bool), 2), out)
    assert abs(out[0]) < 1e-12 * 5e-7 * prm.alpha_d


def test_a_periodic_side_shorter_than_the_support_is_refused():
    pos = np.array([[0.001, 0.001, 0.001]])
    h = 2 * D
    prm = params(CUBIC_SPLINE, h, 3)
    with pytest.raises(ValueError, match="porosity_sum = 'pairs'"):
        lattice_grain_sums(pos, np.ones(1), np.ones(1, bool), h / 8, prm,
                           Domain(np.zeros(3), np.array([0.006, 1.0, 1.0]),
                                  np.array([True, False, False]), 3), np.zeros(1))

"""The fluid's time integrators against their update formulas written out in NumPy (the oracle):
every fluid particle takes the step, every boundary particle keeps its state, and periodic axes
wrap. Until this test the Verlet scheme's density update was lost in the compiled loop (a
tuple unpack of the bundle's arrays under prange) and no test saw it."""
import numpy as np
import pytest

from sphdem.sph.integrators import integrate_fluid, symplectic_correct, symplectic_predict
from sphdem.state import FLUID, WALL, FluidArrays, LevelArrays

N = 257
DT = 1e-3
LO = np.array([0.0, 0.0, 0.0])
BOX = np.array([1.0, 0.0, 0.0])  # x periodic, y and z open


def _state(seed=3):
    rng = np.random.default_rng(seed)

    def vec():
        return rng.random((N, 3))

    def col():
        return rng.random(N)

    kind = np.where(rng.random(N) < 0.8, FLUID, WALL).astype(np.int8)
    pos = vec()
    pos[:5, 0] = 0.9999  # some particles cross the periodic end
    vel = vec() * 50.0
    fluid = FluidArrays(pos, vel, vec(), col() + 1000.0, col(), kind, col(), col(), col(),
                        rng.random((N, 6)), col(), vec() * 10.0, col() * 100.0, vec(), np.ones(N),
                        vec(), vec())
    level = LevelArrays(vec(), vec(), col() + 1000.0)
    return fluid, level


def _copies(fluid, level):
    return (fluid._replace(pos=fluid.pos.copy(), vel=fluid.vel.copy(), rho=fluid.rho.copy()),
            LevelArrays(level.pos.copy(), level.vel.copy(), level.rho.copy()))


def _wrap(x):
    x = x.copy()
    x[:, 0] = LO[0] + np.mod(x[:, 0] - LO[0], BOX[0])
    return x


@pytest.mark.parametrize("euler", [False, True])
def test_verlet_step_matches_its_formulas(euler):
    before, level_before = _state()
    fluid, level = _copies(before, level_before)
    integrate_fluid(fluid, level, DT, euler, LO, BOX)
    f = before.kind == FLUID
    a, dr = before.acc, before.drho
    if euler:
        rho = before.rho + DT * dr
        vel = before.vel + DT * a
    else:
        rho = level_before.rho + 2.0 * DT * dr
        vel = level_before.vel + 2.0 * DT * a
    pos = _wrap(before.pos + DT * before.vel + 0.5 * DT * DT * a)
    np.testing.assert_allclose(fluid.rho[f], rho[f], rtol=1e-15)
    np.testing.assert_allclose(fluid.vel[f], vel[f], rtol=1e-14)
    np.testing.assert_allclose(fluid.pos[f], pos[f], rtol=1e-14, atol=1e-15)
    np.testing.assert_array_equal(level.rho[f], before.rho[f])  # level n is kept as n - 1
    np.testing.assert_array_equal(level.vel[f], before.vel[f])
    for name in ("pos", "vel", "rho"):  # boundary particles are not integrated
        np.testing.assert_array_equal(getattr(fluid, name)[~f], getattr(before, name)[~f])


def test_symplectic_step_matches_its_formulas():
    before, level_before = _state(5)
    fluid, start = _copies(before, level_before)
    f = before.kind == FLUID
    symplectic_predict(fluid, start, DT, LO, BOX)
    np.testing.assert_allclose(fluid.rho[f], (before.rho + 0.5 * DT * before.drho)[f],
                               rtol=1e-15)
    np.testing.assert_allclose(fluid.vel[f], (before.vel + 0.5 * DT * before.acc)[f],
                               rtol=1e-15)
    np.testing.assert_allclose(fluid.pos[f], _wrap(before.pos + 0.5 * DT * before.vel)[f],
                               rtol=1e-14, atol=1e-15)
    for name in ("pos", "vel", "rho"):  # level n kept
        np.testing.assert_array_equal(getattr(start, name)[f], getattr(before, name)[f])
    # the corrector with new rates at n + 1/2
    rates = _state(11)[0]
    mid = fluid._replace(acc=rates.acc, drho=rates.drho)
    symplectic_correct(mid, start, DT, LO, BOX)
    v_new = before.vel + DT * rates.acc
    np.testing.assert_allclose(mid.vel[f], v_new[f], rtol=1e-15)
    np.testing.assert_allclose(mid.rho[f], (before.rho + DT * rates.drho)[f], rtol=1e-15)
    np.testing.assert_allclose(mid.pos[f], _wrap(before.pos + 0.5 * DT * (before.vel + v_new))[f],
                               rtol=1e-14, atol=1e-15)
    for name in ("pos", "vel", "rho"):
        np.testing.assert_array_equal(getattr(mid, name)[~f], getattr(before, name)[~f])

"""The CUDA backend's cell sort and re-sort (backends/cuda_sort.py) against the CPU's counting
sort and np.take, on Numba's CUDA simulator (tests/conftest.py turns it on): the same grid,
order and cell starts exactly, and a pure-water run whose neighbour rebuilds copy nothing back
to the host."""
import copy
from dataclasses import fields

import numpy as np
import pytest

pytest.importorskip("numba.cuda", reason="numba-cuda is not installed (the [cuda] extra)")

import sphdem  # noqa: E402
from backend_comparison import assert_close, watch_copies_back  # noqa: E402
from sphdem.backends import cpu  # noqa: E402
from sphdem.backends.device import THREADS_PER_BLOCK  # noqa: E402
from sphdem.coupling.drivers import grains_near_fluid  # noqa: E402
from sphdem.state import FLUID, WALL, SphParticles, take_rows  # noqa: E402

gpu = pytest.importorskip("sphdem.backends.cuda")
sort = pytest.importorskip("sphdem.backends.cuda_sort")

DOMAIN_LO, DOMAIN_HI = np.zeros(3), np.ones(3)


def _points(n, dim, seed, clustered=False):
    rng = np.random.default_rng(seed)
    pos = rng.random((n, 3))
    if clustered:  # most points in a few cells: long cells for the per-cell ordering
        pos[: n // 2] = 0.5 + 0.01 * rng.random((n // 2, 3))
    if dim == 2:
        pos[:, 1] = 0.0
    return pos


@pytest.mark.parametrize("dim, periodic, clustered", [
    (3, (False, False, False), False), (2, (True, False, False), False),
    (3, (True, True, False), True), (2, (False, False, False), True)])
def test_the_cell_sort_is_the_cpus(dim, periodic, clustered):
    pos = _points(500, dim, seed=dim, clustered=clustered)
    periodic = np.array(periodic)
    cell_size = 0.07 if dim == 2 else 0.1  # 196 or 1,000 cells: a scan over 2 or 8 blocks
    a = cpu.cell_sort(pos, cell_size, DOMAIN_LO, DOMAIN_HI, periodic, dim)
    b = gpu.cell_sort(pos, cell_size, DOMAIN_LO, DOMAIN_HI, periodic, dim)
    gpu.to_host()
    for name in ("origin", "shape", "box_length"):
        np.testing.assert_array_equal(getattr(a[0], name), getattr(b[0], name))
    assert a[0].count > THREADS_PER_BLOCK  # the scan crossed blocks
    np.testing.assert_array_equal(a[2], b[2])
    np.testing.assert_array_equal(a[1], b[1])
    assert np.diff(a[2]).max() > (50 if clustered else 1)


@pytest.mark.slow  # 75 s on the simulator
def test_the_scan_over_three_levels_of_blocks():
    """More values than one block's threads squared (a grid of more than 16,384 cells): the
    blocks' totals are scanned in turn, and theirs."""
    values = np.random.default_rng(3).integers(0, 5, THREADS_PER_BLOCK ** 2 + 37)
    device = sort.cuda.to_device(values.astype(np.int64))
    sort.inclusive_scan(device)
    np.testing.assert_array_equal(device.copy_to_host(), np.cumsum(values))


def test_take_rows_is_nps_take():
    """Every array of the particles (persistent and work), permuted less 20 rows (a removal),
    equal to state.take_rows's."""
    n = 300
    rng = np.random.default_rng(4)
    particles = SphParticles.from_arrays(rng.random((n, 3)), rng.random((n, 3)),
                                         1000.0 + rng.random(n), rng.random(n),
                                         rng.integers(0, 3, n).astype(np.int8))
    particles.acc[:] = rng.random((n, 3))
    twin = copy.deepcopy(particles)
    index = rng.permutation(n)[: n - 20]
    take_rows(particles, index)
    gpu.take_rows(twin, index)
    gpu.to_host()
    for f in fields(particles):
        a, b = getattr(particles, f.name), getattr(twin, f.name)
        if isinstance(a, np.ndarray):
            assert a.shape[0] == n - 20
            np.testing.assert_array_equal(a, b, err_msg=f.name)


def test_the_row_picks_are_numpys():
    """take, nonzero_rows and mark_rows (the coupling's rebuild) against NumPy, and the rows of a
    grain->fluid table that hold a fluid particle against a brute-force look at each row."""
    rng = np.random.default_rng(5)
    flags = (rng.random(1000) < 0.3).astype(np.int32)  # 1,000 entries: a scan over 8 blocks
    rows = gpu.nonzero_rows(flags)
    table = rng.integers(0, 50, (1000, 6)).astype(np.int32)
    picked = gpu.take(table, rows)
    marks = np.zeros(1000, dtype=bool)
    gpu.mark_rows(marks, rows)
    counts = rng.integers(0, 7, 1000).astype(np.int32)
    kind = np.where(rng.random(50) < 0.8, WALL, FLUID).astype(np.int8)
    near = gpu.grains_near_fluid(table, counts, kind)
    gpu.to_host()
    np.testing.assert_array_equal(rows, np.flatnonzero(flags))
    np.testing.assert_array_equal(picked, table[np.flatnonzero(flags)])
    np.testing.assert_array_equal(marks, flags != 0)
    brute = [any(kind[j] == FLUID for j in table[k, :counts[k]]) for k in range(1000)]
    np.testing.assert_array_equal(near, brute)
    np.testing.assert_array_equal(grains_near_fluid(table, counts, kind), brute)
    assert 0 < np.count_nonzero(brute) < 1000
    assert gpu.nonzero_rows(np.zeros(5, dtype=np.int32)).shape == (0,)


def test_a_water_run_rebuilds_its_lists_on_the_device(monkeypatch):
    """The dam break's rebuilds (the sort, the re-sort of every array and the table) stay on
    the device: no copy back until the state is asked for, and the CPU run's state after."""
    # no skin: a rebuild at every step
    case = ["sph.dx=0.1", "sph.skin=0", "output.progress=false", "output.vtk=false"]
    runs = []
    for backend in ("cpu", "cuda"):
        sim = sphdem.Simulation(sphdem.load_case("dam-break", case + [f"run.backend={backend}"]))
        sim.advance()  # the first steps' set-up
        copies_back = (watch_copies_back(monkeypatch, gpu.MIRROR) if backend == "cuda"
                       else [])
        rebuilds = sim.rebuilds
        while sim.rebuilds < rebuilds + 2:
            sim.advance()
            assert sim.step < 10, "no rebuild in 10 steps"
        assert not copies_back
        runs.append(sim)
    cpu_run, gpu_run = runs
    assert gpu_run.step == cpu_run.step
    gpu_run.state_on_host()
    assert_close(cpu_run.particles.arrays(), gpu_run.particles.arrays(), "rebuilt run")

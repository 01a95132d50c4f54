"""The paper model's bed boundary on the CUDA backend (backends/cuda_bed.py) against the CPU
backend's loops (coupling/bed.py), on Numba's CUDA simulator: the same surface, hold, boundary
points and pids exactly (a column's top is a max, the nodes are compacted in the CPU's order),
and the particles' rebuild (kind flags, stacked rows, filled arrays) in device memory."""
import numpy as np
import pytest

pytest.importorskip("numba.cuda", reason="numba-cuda is not installed (the [cuda] extra)")

from sphdem.backends import cpu  # noqa: E402
from sphdem.coupling.bed import SurfaceHold, bed_particle_nodes, bed_surface  # noqa: E402
from sphdem.state import BED_WALL, FREE_GRAIN  # noqa: E402
from test_bed_boundary import random_bed  # noqa: E402

gpu = pytest.importorskip("sphdem.backends.cuda")


def _rebuild(backend, dim, hold_time):
    """Three rebuilds of the random bed, its grains lowered between them, with a hold where
    hold_time > 0: each one's surface, points and pids, and the hold's arrays, on the host."""
    lattice, (lo, hi), grain_pos, radius, resting, fluid_pos, kind = random_bed(dim)
    columns = lattice.columns(lo, hi)
    hold = SurfaceHold(hold_time, columns) if hold_time > 0 else None
    out = []
    for n, time in enumerate((0.0, 0.05, 0.2)):
        pos = grain_pos - [0.0, 0.0, 0.004 * n]
        surface = bed_surface(backend, lattice, columns, pos, radius, resting, time, hold)
        pts, pid = bed_particle_nodes(backend, surface, fluid_pos, kind, 11)
        backend.to_host()
        out.append((surface.tops.copy(), pts.copy(), pid.copy()))
    if hold is not None:
        out.append((hold.tops.copy(), hold.lower_since.copy()))
    return out


@pytest.mark.parametrize("dim,hold_time", [(2, 0.0), (2, 0.1), (3, 0.1)])
def test_the_bed_rebuild_kernels_match_the_cpu_loops(dim, hold_time):
    cpu_out, gpu_out = _rebuild(cpu, dim, hold_time), _rebuild(gpu, dim, hold_time)
    for expected, got in zip(cpu_out, gpu_out):
        for a, b in zip(expected, got):
            np.testing.assert_array_equal(a, b)
    tops, pts, _ = cpu_out[1]
    assert np.isfinite(tops).sum() > 10 and len(pts) > 100
    first_tops = cpu_out[0][0]
    if hold_time > 0:  # lowered by 4 mm after 0.05 s: held; by 8 mm after 0.2 s: followed
        np.testing.assert_array_equal(cpu_out[1][0], first_tops)
        np.testing.assert_allclose(cpu_out[2][0], first_tops - 0.008, rtol=0, atol=1e-15)
    else:
        np.testing.assert_allclose(cpu_out[1][0], first_tops - 0.004, rtol=0, atol=1e-15)


def test_the_slow_rule_and_the_particles_rebuild_match_the_cpu():
    rng = np.random.default_rng(5)
    n = 300
    kind = np.where(rng.random(n) < 0.8, FREE_GRAIN, 1).astype(np.int8)
    contacts = rng.integers(0, 3, n).astype(np.int32)
    vel = rng.normal(0.0, 0.02, (n, 3))
    slow = {}
    for backend in (cpu, gpu):
        out = backend.empty(n, np.bool_)
        backend.slow_grains(kind, contacts, vel, 0.02, out)
        backend.to_host()
        slow[backend] = out
    np.testing.assert_array_equal(slow[cpu], slow[gpu])
    assert 0 < slow[cpu].sum() < n
    expected = (kind != FREE_GRAIN) | ((contacts > 0) & (np.linalg.norm(vel, axis=1) < 0.02))
    np.testing.assert_array_equal(slow[cpu], expected)
    particle_kind = rng.integers(0, 4, n).astype(np.int8)
    first, second = rng.random((n, 3)), rng.random((17, 3))
    made = []
    for backend in (cpu, gpu):
        flags = backend.empty(n, np.bool_)
        backend.flag_values(particle_kind, BED_WALL, False, flags)
        stacked = backend.stack_rows(first, second)
        stacked_1d = backend.stack_rows(np.ascontiguousarray(first[:, 0]), second[:, 1].copy())
        filled = backend.full((5, 3), -2.5, np.float64), backend.full(4, BED_WALL, np.int8)
        backend.to_host()
        made.append((flags, stacked, stacked_1d) + filled)
    for a, b in zip(*made):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(made[0][0], particle_kind != BED_WALL)
    np.testing.assert_array_equal(made[1][1], np.concatenate([first, second]))
    np.testing.assert_array_equal(made[1][3], np.full((5, 3), -2.5))
    assert made[1][4].dtype == np.int8 and (made[1][4] == BED_WALL).all()

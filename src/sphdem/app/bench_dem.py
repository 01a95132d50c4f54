"""`sphdem bench dem`: throughput of grain sub-steps on settled beds.

A settled bed is deposited once (and cached) on a small periodic footprint, then tiled side by
side to the benchmark size (periodic too), so the tiled bed is at rest like the tile. Every case
uses the LAMMPS reference settings of issue 3: 1 mm grains, K^n = 1000 N/m, e = 0.5, mu = 0.6,
dt = t_c/50 (dem.dt_factor = 0.05 of Eq. 35).
"""
import time

import numpy as np

from .bench import format_phases, peak_bytes, phases_ms
from ..case.grain_builders import deposit_bed, grain_system
from ..case.schema import apply_overrides, load_case
from ..dem.walls import PlaneWalls
from ..state import Grains

SETTINGS = ["grains.diameter=1e-3", "grains.diameter_spread=0.1", "dem.normal_stiffness=1000",
            "dem.restitution=0.5", "dem.friction=0.6", "dem.dt_factor=0.05"]
#: the tile that is deposited: (length, depth, height) in m
TILE = {2: (0.05, 0.0, 0.04), 3: (0.015, 0.015, 0.012)}
#: (label, dim, tiles along x, tiles along y, sub-steps timed)
CASES = [
    ("bed-2d-12k", 2, 6, 1, 2000),
    ("bed-2d-50k", 2, 25, 1, 1000),
    ("bed-2d-100k", 2, 50, 1, 500),
    ("bed-2d-200k", 2, 100, 1, 250),
    ("bed-3d-11k", 3, 2, 2, 1000),
    ("bed-3d-44k", 3, 4, 4, 400),
    ("bed-3d-198k", 3, 9, 8, 200),
]
#: the size of issue 22's GPU goal, run only on the CUDA backend (`--set run.backend=cuda`)
DEVICE_CASES = [("bed-3d-1m", 3, 19, 19, 200)]


def tile_case(dim, extra=()):
    """The tile's case (the bed is deposited with it, on the CPU); `extra`: keys for the
    benchmark's system (run.backend)."""
    length, depth, height = TILE[dim]
    return load_case({"geometry": {"kind": "bed"}}, SETTINGS + [
        f"case.dim={dim}", f"geometry.bed_length={length}", f"geometry.bed_depth={depth or 0.01}",
        f"geometry.bed_height={height}", "output.progress=false", *extra])


def tiled_bed(dim, nx, ny):
    """A bed deposited on a small footprint that is periodic along x (and y in 3D), repeated
    nx x ny times into a periodic bed nx (ny) times larger. Because the tile is periodic, the copies
    fit without seams, and its contact springs carry over (a contact across the tile's period
    joins neighbouring copies), so the tiled bed starts at rest like the tile."""
    case = tile_case(dim)
    length, depth, height = TILE[dim]
    lo = np.zeros(3)
    hi = np.array([length, depth, height])
    periodic = np.array([True, dim == 3, False])
    tile = deposit_bed(case, lo, hi, floor_only(), periodic).state
    n_tile = len(tile["pid"])
    assert np.array_equal(np.sort(tile["pid"]), np.arange(n_tile))
    partners = tile["contact_partner_pid"]
    pos_of_pid = np.empty((n_tile, 3))
    pos_of_pid[tile["pid"]] = tile["pos"]
    # +1 / -1 where a contact reaches across the tile's period along x (y)
    crossing = []
    for axis, size in ((0, length), (1, depth if dim == 3 else 0.0)):
        gap = np.where(partners >= 0, pos_of_pid[np.maximum(partners, 0), axis]
                       - tile["pos"][:, axis, None], 0.0)
        crossing.append(np.where(gap < -0.5 * size, 1, np.where(gap > 0.5 * size, -1, 0))
                        if size > 0 else np.zeros_like(partners))
    copies = []
    for i in range(nx):
        for j in range(ny):
            shifted = dict(tile)
            shifted["pos"] = tile["pos"] + np.array([i * length, j * depth, 0.0])
            shifted["pid"] = tile["pid"] + (i * ny + j) * n_tile
            partner_tile = ((i + crossing[0]) % nx) * ny + (j + crossing[1]) % ny
            shifted["contact_partner_pid"] = np.where(partners >= 0,
                                                      partners + partner_tile * n_tile, -1)
            copies.append(shifted)
    state = {key: np.concatenate([c[key] for c in copies]) for key in tile}
    hi_all = np.array([nx * length, ny * depth, height])
    return case, state, floor_only(), lo, hi_all, periodic


def floor_only():
    walls = PlaneWalls()
    walls.add("floor", (0, 0, 0), (0, 0, 1))
    return walls


def bench_case(label, dim, nx, ny, substeps, extra=()):
    _, state, walls, lo, hi, periodic = tiled_bed(dim, nx, ny)
    system = grain_system(tile_case(dim, extra), Grains.from_persistent(state), walls, lo, hi,
                          periodic=periodic)
    system.restore(state, {})
    system.run(20)  # compile, first list
    builds = system.contacts.builds
    system.timers.seconds.clear()
    start = time.perf_counter()
    system.run(substeps)
    # a GPU backend's last kernels may still run: the copy back waits for them (and the
    # contact counts and speeds below are read on the host)
    system.backend.to_host()
    wall = time.perf_counter() - start
    phases = system.timers.per_step(substeps)
    n = len(system.grains)
    per_grain = peak_bytes(system, lambda: system.run(10)) / n
    rate = n * substeps / wall
    contacts = float(system.contact_count.mean())
    contact_seconds = phases.get("grain contacts", 0.0) * substeps
    print(f"{label}: {rate / 1e6:.3f} M grain-steps/s, {contacts:.2f} contacts/grain, "
          f"{per_grain:.0f} B/grain   [N = {n}, {substeps} sub-steps in {wall:.2f} s, "
          f"list width {system.contacts.capacity}, {system.contacts.builds - builds} rebuilds, "
          f"max speed {system.speeds().max():.2e} m/s]", flush=True)
    print(f"  per sub-step: {format_phases(phases)}; contacts at "
          f"{contacts * n * substeps / max(contact_seconds, 1e-12) / 1e6:.1f} M contacts/s",
          flush=True)
    return {"suite": "dem", "label": label, "n": n, "dim": dim, "steps": substeps, "wall": wall,
            "rate": rate, "contacts": contacts, "bytes_per_particle": per_grain,
            "phases_ms": phases_ms(phases)}


def run_dem_benchmarks(quick: bool = False, only: str | None = None, extra=()) -> list:
    """The grain suite; `only` picks the cases whose label contains it; `extra`: case keys
    (KEY=VALUE) for the benchmark's systems, e.g. run.backend=cuda, which adds DEVICE_CASES."""
    results = []
    on_device = apply_overrides({}, list(extra)).get("run", {}).get("backend") == "cuda"
    for label, dim, nx, ny, substeps in CASES + (DEVICE_CASES if on_device else []):
        if only and only not in label:
            continue
        if quick:
            nx, ny, substeps = min(nx, 2), min(ny, 2), 20
        results.append(bench_case(label, dim, nx, ny, substeps, extra))
    return results

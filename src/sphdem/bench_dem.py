"""`sphdem bench dem`: throughput of grain sub-steps on settled beds.

A settled bed is deposited once (and cached) on a small footprint, then tiled side by side to
the benchmark size; the tiles met at wall planes, so the tiled bed is at rest too. Every case
uses the LAMMPS reference settings of issue 3: 1 mm grains, K^n = 1000 N/m, e = 0.5, mu = 0.6,
dt = t_c/50 (dem.dt_factor = 0.05 of Eq. 35).
"""
import time
import tracemalloc

import numpy as np

from .case.grain_builders import box_walls, deposit_bed, grain_system
from .case.schema import load_case
from .state import Grains

SETTINGS = ["grains.diameter=1e-3", "grains.diameter_spread=0.1", "dem.normal_stiffness=1000",
            "dem.restitution=0.5", "dem.friction=0.6", "dem.dt_factor=0.05"]
#: the tile that is deposited: (length, depth, height) in m
TILE = {2: (0.05, 0.0, 0.04), 3: (0.015, 0.015, 0.012)}
#: (label, dim, tiles along x, tiles along y, sub-steps timed)
CASES = [
    ("bed-2d-12k", 2, 6, 1, 2000),
    ("bed-2d-50k", 2, 25, 1, 1000),
    ("bed-2d-100k", 2, 50, 1, 500),
    ("bed-3d-50k", 3, 4, 4, 400),
    ("bed-3d-200k", 3, 8, 8, 200),
]


def tile_case(dim):
    length, depth, height = TILE[dim]
    return load_case({"geometry": {"kind": "bed"}}, SETTINGS + [
        f"case.dim={dim}", f"geometry.bed_length={length}", f"geometry.bed_depth={depth or 0.01}",
        f"geometry.bed_height={height}", "output.progress=false"])


def tiled_bed(dim, nx, ny):
    """The cached tile repeated nx x ny times, with its contact springs (ids shifted per tile),
    so that the tiled bed starts at rest like the tile."""
    case = tile_case(dim)
    length, depth, height = TILE[dim]
    lo = np.zeros(3)
    hi = np.array([length, depth, height])
    tile = deposit_bed(case, lo, hi, box_walls(lo, hi, dim)).state
    n_tile = int(tile["pid"].max()) + 1
    copies = []
    for index, (i, j) in enumerate((i, j) for i in range(nx) for j in range(ny)):
        shifted = dict(tile)
        shifted["pos"] = tile["pos"] + np.array([i * length, j * depth, 0.0])
        for key in ("pid", "contact_partner_pid", "bond_partner"):
            ids = tile[key]
            shifted[key] = np.where(ids >= 0, ids + index * n_tile, ids)
        copies.append(shifted)
    state = {key: np.concatenate([c[key] for c in copies]) for key in tile}
    hi_all = np.array([nx * length, ny * depth, height])
    return case, state, box_walls(lo, hi_all, dim), lo, hi_all


def bench_case(label, dim, nx, ny, substeps):
    case, state, walls, lo, hi = tiled_bed(dim, nx, ny)
    tracemalloc.start()
    system = grain_system(case, Grains.from_persistent(state), walls, lo, hi)
    system.restore(state, {})
    system.run(20)  # compile, first list
    tracemalloc.reset_peak()
    base = tracemalloc.get_traced_memory()[0]
    builds = system.contacts.builds
    start = time.perf_counter()
    system.run(substeps)
    wall = time.perf_counter() - start
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    n = len(system.grains)
    rate = n * substeps / wall
    contacts = float(system.contact_count.mean())
    per_grain = max(peak, base) / n
    print(f"{label}: {rate / 1e6:.3f} M grain-steps/s, {contacts:.2f} contacts/grain, "
          f"{per_grain:.0f} B/grain   [N = {n}, {substeps} sub-steps in {wall:.2f} s, "
          f"list width {system.contacts.capacity}, {system.contacts.builds - builds} rebuilds, "
          f"max speed {system.speeds().max():.2e} m/s]", flush=True)
    return {"label": label, "n": n, "rate": rate, "contacts": contacts, "bytes": per_grain}


def run_dem_benchmarks(quick: bool = False) -> int:
    for label, dim, nx, ny, substeps in CASES:
        if quick:
            nx, ny, substeps = min(nx, 2), min(ny, 2), 20
        bench_case(label, dim, nx, ny, substeps)
    return 0

"""Settled beds: grains deposited under gravity in a walled region, checked at rest, measured
(porosity) and cached on disk so that a case does not settle the same bed twice."""
import hashlib
import json
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from ..errors import CaseError
from ..progress import LOG_INTERVAL
from ..state import Grains

#: bump when the deposition procedure or the saved state changes, so that stale cached beds are
#: not reused
BED_FORMAT = 8
#: grain volume fraction of a start lattice versus a settled random packing, 2D (per slab
#: thickness d50, hexagonal start) and 3D (cubic start): used to fill enough grains to settle
#: above the target height, which is then trimmed flat
SETTLED_FRACTION = {2: 0.56, 3: 0.60}
FILL_MARGIN = 1.15
#: the porosity a deposited bed is promised to reach (docs/validation.md, bed)
POROSITY_RANGE = {2: (0.36, 0.50), 3: (0.34, 0.48)}
#: grains closer than this many d50 to a wall or the top are left out of the porosity window
POROSITY_MARGIN = 2.0


def draw_radii(count: int, d50: float, spread: float, rng) -> np.ndarray:
    """Radii of diameters uniform in d50 (1 +/- spread)."""
    if spread == 0.0:
        return np.full(count, 0.5 * d50)
    return 0.5 * d50 * rng.uniform(1.0 - spread, 1.0 + spread, count)


def start_lattice(lo, hi, spacing: float, dim: int, jitter: float, rng) -> np.ndarray:
    """Centres on a lattice (hexagonal rows in 2D, cubic in 3D) inside the box [lo, hi], each
    moved by a random offset of up to `jitter` (a length) to break the symmetry."""
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    half = 0.5 * spacing
    if dim == 2:
        row_height = spacing * math.sqrt(3.0) / 2.0
        rows = int(math.floor((hi[2] - lo[2] - spacing) / row_height)) + 1
        pts = []
        for r in range(max(rows, 0)):
            x0 = lo[0] + half + (half if r % 2 else 0.0)
            xs = np.arange(x0, hi[0] - half + 1e-12, spacing)
            pts.append(np.column_stack([xs, np.zeros_like(xs),
                                        np.full_like(xs, lo[2] + half + r * row_height)]))
        pts = np.vstack(pts) if pts else np.zeros((0, 3))
        offset = rng.uniform(-jitter, jitter, (len(pts), 3))
        offset[:, 1] = 0.0
    else:
        axes = [np.arange(lo[a] + half, hi[a] - half + 1e-12, spacing) for a in range(3)]
        grid = np.meshgrid(*axes, indexing="ij")
        pts = np.column_stack([g.ravel() for g in grid])
        offset = rng.uniform(-jitter, jitter, (len(pts), 3))
    return pts + offset


def fill_height(target_height: float, spacing: float, d50: float, dim: int) -> float:
    """How high to stack the start lattice so that the settled bed exceeds target_height."""
    if dim == 2:
        lattice = (math.pi / 6.0) * d50**3 / (spacing**2 * math.sqrt(3.0) / 2.0 * d50)
    else:
        lattice = (math.pi / 6.0) * d50**3 / spacing**3
    return target_height * FILL_MARGIN * SETTLED_FRACTION[dim] / lattice


def porosity(grains: Grains, lo, hi, dim: int, d50: float) -> float:
    """1 - (volume of the grains whose centres lie in the window) / (window volume), in a window
    POROSITY_MARGIN d50 inside the region [lo, hi]. In 2D the window is a slab d50 thick
    (docs/paper_model.md 3: a grain stands for V_k / t per unit depth, t = d50)."""
    margin = POROSITY_MARGIN * d50
    wlo = np.asarray(lo, float) + margin
    whi = np.asarray(hi, float) - margin
    axes = (0, 2) if dim == 2 else (0, 1, 2)
    inside = np.ones(len(grains), dtype=bool)
    size = 1.0
    for a in axes:
        inside &= (grains.pos[:, a] >= wlo[a]) & (grains.pos[:, a] < whi[a])
        size *= whi[a] - wlo[a]
    if dim == 2:
        size *= d50
    if size <= 0:
        return float("nan")
    solid = float(np.sum((4.0 / 3.0) * np.pi * grains.radius[inside] ** 3))
    return 1.0 - solid / size


def settle(system, rest_speed: float, max_time: float, hold_time: float = 0.0,
           ignore_unstable: bool = False, check_every: int = 200, label: str | None = None) -> bool:
    """Step until every free grain has stayed slower than rest_speed for hold_time;
    False if max_time passes first. With ignore_unstable, grains with too few contacts to rest
    (unstable_grains: a sphere rolling alone on the floor never stops) are not waited for.
    With a label, a line of progress goes to stderr every LOG_INTERVAL seconds. The speeds are
    checked every `check_every` steps, or less often where the grain step is so short that a
    grain falling from rest would not yet be at twice rest_speed by the first check (0.2 mm
    sand: 200 steps are 30 us, 0.3 mm/s of fall, and a bed still in the air read as at rest)."""
    gravity = math.hypot(system.params.gx, system.params.gy, system.params.gz)
    if gravity > 0.0:
        check_every = max(check_every, math.ceil(2.0 * rest_speed / (gravity * system.dt)))
    deadline = system.time + max_time
    resting_since = None
    start_wall = last_log = time.perf_counter()
    start_time = system.time
    while system.time < deadline:
        system.run(check_every)
        speeds = system.speeds()
        if label is not None and time.perf_counter() - last_log >= LOG_INTERVAL:
            last_log = time.perf_counter()
            print(f"[sphdem] bed: {label}, {len(system.grains)} grains: "
                  f"{system.time - start_time:.4f} s simulated (at most {max_time:g}), "
                  f"max speed {speeds.max(initial=0.0):.2e} m/s (rest below {rest_speed:g}), "
                  f"wall {last_log - start_wall:.0f} s", file=sys.stderr, flush=True)
        if ignore_unstable:
            speeds = speeds[~unstable_grains(system)[system.free()]]
        if not np.isfinite(speeds).all():
            raise CaseError("the bed deposition produced non-finite grain speeds: the grain "
                            "step is too large for the contacts; lower dem.dt_factor")
        if speeds.max(initial=0.0) >= rest_speed:
            resting_since = None
        elif resting_since is None:
            resting_since = system.time
        if resting_since is not None and system.time - resting_since >= hold_time:
            return True
    return False


def unstable_grains(system) -> np.ndarray:
    """Free grains with fewer contacts than a resting grain needs against gravity (2 in 2D,
    3 in 3D): perched on a single grain, they would roll off later."""
    return system.free() & (system.contact_count < system.dim)


@dataclass
class SettledBed:
    """A settled bed: the full grain state (GrainSystem.state_arrays(), tangential springs
    included, so that the bed stays at rest when a case restores it)."""

    state: dict
    porosity: float
    settle_time: float
    from_cache: bool
    cache_path: str | None = None
    #: grains taken out after the last settling round, on too few contacts to rest
    rattlers_removed: int = 0

    @property
    def grains(self) -> Grains:
        return Grains.from_persistent(self.state)


def cache_dir() -> Path:
    root = os.environ.get("SPHDEM_CACHE_DIR")
    return Path(root) if root else Path.home() / ".cache" / "sphdem" / "beds"


def cache_key(inputs: dict) -> str:
    text = json.dumps({"format": BED_FORMAT, **inputs}, sort_keys=True, default=float)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def load_cached(key: str):
    path = cache_dir() / f"bed_{key}.h5"
    if not path.exists():
        return None
    try:
        with h5py.File(path, "r") as f:
            if not f.attrs.get("complete", False):
                return None
            state = {k: f[k][()] for k in f}
            return SettledBed(state, float(f.attrs["porosity"]), float(f.attrs["settle_time"]),
                              True, str(path), int(f.attrs.get("rattlers_removed", 0)))
    except OSError:
        return None


def store_cached(key: str, bed: SettledBed) -> str | None:
    """Write atomically (temporary file, then rename); an unwritable cache is not an error."""
    path = cache_dir() / f"bed_{key}.h5"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + f".{os.getpid()}.partial")
        with h5py.File(tmp, "w") as f:
            for k, v in bed.state.items():
                f.create_dataset(k, data=v)
            f.attrs["porosity"] = bed.porosity
            f.attrs["settle_time"] = bed.settle_time
            f.attrs["rattlers_removed"] = bed.rattlers_removed
            f.attrs["complete"] = True
        os.replace(tmp, path)
        return str(path)
    except OSError:
        return None

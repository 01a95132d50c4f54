"""From a validated case to a GrainSystem: grains, walls, contact parameters, the grain step."""
from dataclasses import dataclass, field

import math

import numpy as np

from ..backends import backend, backend_for
from ..dem.wall_contacts import wall_overlaps
from ..dem.contact import CONTACT_LAWS
from ..dem.hertz import effective_modulus, effective_shear_modulus, hertz_damping_factor
from ..dem.laws import restitution_damping_factor
from ..dem.packing import (POROSITY_RANGE, SettledBed, cache_key, draw_radii, fill_height,
                           load_cached, porosity, settle, start_lattice, store_cached,
                           unstable_grains)
from ..dem.sleep import AtRest, NeverSleep, SleepParams
from ..dem.substeps import BySize
from ..dem.system import GrainSystem, check_rows_per_grain
from ..dem.walls import PlaneWalls
from ..state import Grains
from .dem_schema import (HERTZ_KEYS, BedGeometry, ColumnCollapseGeometry, GrainImpactGeometry,
                         InclineGeometry, critical_grain_step)
from .records import DemParams, dem_record
from .schema_base import CaseError

#: grains-only domains: how far past the walls a grain may go before it counts as escaped,
#: in units of the region's largest size
ESCAPE_MARGIN = 1.0
#: a grain may start pressed into a wall by this share of its radius (a settled bed's weight)
WALL_OVERLAP_TOLERANCE = 0.05
#: at most this many rounds of removing perched grains and settling again
PRUNE_ROUNDS = 3


@dataclass
class GrainScene:
    system: GrainSystem
    info: dict = field(default_factory=dict)  # porosity, cache use, ...


def hertz_params(dem) -> dict:
    """The Hertz-Mindlin entries of DemParams (zero for the linear law): E* and G* of two
    grains and of a grain and a wall, and the damping alpha from the restitution (0 with
    normal_damping = 0)."""
    if dem.contact != "hertz-mindlin":
        return {}
    grain = (dem.youngs_modulus, dem.poisson_ratio)
    wall = (dem.wall_youngs_modulus, dem.wall_poisson_ratio)
    elastic = dem.normal_damping == 0.0
    return dict(contact_modulus=effective_modulus(*grain, *grain),
                contact_shear_modulus=effective_shear_modulus(*grain, *grain),
                wall_contact_modulus=effective_modulus(*grain, *wall),
                wall_contact_shear_modulus=effective_shear_modulus(*grain, *wall),
                hertz_damping=0.0 if elastic else hertz_damping_factor(dem.restitution))


def dem_params(case, global_damping: float = 0.0) -> DemParams:
    """The DEM's record: the keys the schema marks LOOPS as given (case/records.py), and the
    fields derived from keys (dem/params.DEM_DERIVED_FIELDS), here."""
    dem = case.dem
    g = case.gravity
    return dem_record(case, dict(
        **hertz_params(dem),
        tangential_stiffness=dem.resolved_tangential_stiffness(),
        damping_factor=restitution_damping_factor(dem.restitution),
        fixed_dashpot=-1.0 if dem.normal_damping is None else dem.normal_damping,
        dim=case.case.dim, gx=g.x, gy=g.y if case.case.dim == 3 else 0.0, gz=g.z,
        global_damping=global_damping))


def grain_time_step(case, grains: Grains) -> float:
    """dem.dt if given (the schema refused it above Eq. 35), else dt_factor x Eq. 35 for the
    lightest free grain."""
    if case.dem.dt is not None:
        return case.dem.dt
    # the lightest grain is the smallest: the linear law's Eq. 35 and the Rayleigh step both
    # grow with the radius at one density
    smallest = float(grains.radius.min()) if len(grains) else 0.5 * case.grains.diameter
    return case.dem.dt_factor * critical_grain_step(case.dem, smallest, case.grains.density)[0]


def grain_stepper(case, grains: Grains):
    """(dt, stepper) of `dem.substepping` (dem/substeps.py). 'by-size' with grains finer than
    dem.fine_diameter (default grains.smallest_diameter) among coarser ones: dt from the lightest
    coarse grain, and each fine class step ceil(critical coarse step / critical fine step) times
    shorter. Otherwise (or with one class only) the single step of grain_time_step."""
    dem = case.dem
    single = (grain_time_step(case, grains), None)
    if dem.substepping == "single" or not len(grains):
        return single
    fine_radius = 0.5 * (dem.fine_diameter or case.grains.smallest_diameter)
    fine = grains.radius < fine_radius
    if fine.all() or not fine.any():
        return single
    density = case.grains.density
    coarse_step = critical_grain_step(dem, float(grains.radius[~fine].min()), density)[0]
    fine_step = critical_grain_step(dem, float(grains.radius[fine].min()), density)[0]
    inner_steps = math.ceil(coarse_step / fine_step)
    if inner_steps < 2:
        return single
    dt = dem.dt if dem.dt is not None else dem.dt_factor * coarse_step
    return dt, BySize(fine_radius, inner_steps)


def box_walls(lo, hi, dim: int, names=("floor", "x-", "x+", "y-", "y+")) -> PlaneWalls:
    """Floor at lo_z and side walls at the x (and in 3D y) bounds, normals pointing inwards."""
    walls = PlaneWalls()
    planes = {"floor": (lo, (0, 0, 1)), "x-": (lo, (1, 0, 0)), "x+": (hi, (-1, 0, 0)),
              "y-": (lo, (0, 1, 0)), "y+": (hi, (0, -1, 0))}
    for name in names:
        if name[0] == "y" and dim == 2:
            continue
        point, normal = planes[name]
        walls.add(name, point, normal)
    return walls


def grain_sleep(case):
    """The sleep policy of `dem.sleeping` (dem/sleep.py)."""
    dem = case.dem
    if dem.sleeping == "never":
        return NeverSleep()
    params = SleepParams(dem.sleep_speed, dem.wake_speed, dem.sleep_time, dem.wake_force_change,
                         float(np.linalg.norm(case.gravity_vector())))
    return AtRest(params, dem.sleep_check_every)


def grain_system(case, grains, walls, lo, hi, global_damping=0.0, periodic=None,
                 deposition=False) -> GrainSystem:
    """A GrainSystem for the grains in the walled region [lo, hi]: the escape box is the region
    grown by ESCAPE_MARGIN on open axes; a periodic axis spans [lo, hi) exactly. A deposition
    (building a bed) lets no grain sleep: the bed must settle by its laws alone. It runs on the
    CPU backend whatever run.backend names: its settling checks read the grains on the host
    between sub-steps, and the bed it caches serves every backend."""
    periodic = np.zeros(3, dtype=bool) if periodic is None else np.asarray(periodic, bool)
    span = float(np.max(np.asarray(hi) - np.asarray(lo)))
    margin = np.where(periodic, 0.0, ESCAPE_MARGIN * span)
    lo = np.asarray(lo, float) - margin
    hi = np.asarray(hi, float) + margin
    if case.case.dim == 2:
        lo[1] = hi[1] = 0.0
    dt, stepper = grain_stepper(case, grains)
    return GrainSystem(grains, dem_params(case, global_damping), walls, dt,
                       case.dem.skin * case.grains.diameter, lo, hi, periodic,
                       contact_law=CONTACT_LAWS[case.dem.contact],
                       backend=backend("cpu") if deposition else backend_for(case),
                       stepper=stepper,
                       sleep=NeverSleep() if deposition else grain_sleep(case))


#: the keys of the step by size class: with the default dem.fine_diameter a bed, of the grains.*
#: sizes, is one class, stepped alike by both (an explicit fine_diameter keeps them in the key)
STEPPING_KEYS = ("substepping", "fine_diameter")
#: the keys of sleeping grains: a deposition never sleeps (grain_system), so none shapes a bed
SLEEP_KEYS = ("sleeping", "sleep_speed", "wake_speed", "sleep_time", "wake_force_change",
              "sleep_check_every")


def _dem_key(dem) -> dict:
    """The DEM keys that shape a bed: a linear bed's key leaves the Hertz keys out, so that the
    beds cached before the Hertz-Mindlin law keep their keys (and every bed the stepping keys)."""
    exclude = set(STEPPING_KEYS) if dem.fine_diameter is None else set()
    exclude |= set(SLEEP_KEYS)
    exclude |= set(HERTZ_KEYS) if dem.contact == "linear" else set()
    return dem.model_dump(exclude=exclude)


def deposit_bed(case, lo, hi, walls: PlaneWalls, periodic=None) -> SettledBed:
    """Grains rained from a lattice into the walled box [lo, hi] under gravity, settled with an
    extra damping force, trimmed flat at hi_z, then settled with the case's own laws until at
    rest; the grains that cannot rest are taken out, in up to PRUNE_ROUNDS rounds, and those of
    the last round counted (bed_rattlers_removed). A bed longer than 2 bed.tile_length d50 is
    rained as a periodic tile repeated along x. Axes marked periodic have no walls and wrap.
    Cached by every input that shapes the bed."""
    dim = case.case.dim
    gr, bed = case.grains, case.bed
    periodic = [False, False, False] if periodic is None else [bool(p) for p in periodic]
    key = cache_key({"dim": dim, "lo": list(lo), "hi": list(hi), "walls": walls.names,
                     "periodic": periodic,
                     "grains": gr.model_dump(), "dem": _dem_key(case.dem),
                     "bed": bed.model_dump(exclude={"cache"}), "gravity": case.gravity.model_dump()})
    if bed.cache:
        cached = load_cached(key)
        if cached is not None:
            return cached
    d50 = gr.diameter
    tile = bed.tile_length * d50
    if tile > 0 and not periodic[0] and hi[0] - lo[0] > 2 * tile:
        system, deposition_time = _rain_tiled(case, lo, hi, walls, periodic, tile)
        settled = True
    else:
        system, settled = _rain(case, lo, hi, walls, periodic)
        deposition_time = system.time
    # trimmed flat: a new system of the grains below the top, from their positions
    below_top = system.grains.pos[:, 2] + system.grains.radius <= hi[2]
    system = rebuilt_from_positions(case, system, below_top, walls, lo, hi, periodic)
    for _ in range(PRUNE_ROUNDS):
        settled = _damped_then_held(case, system) and settled
        keep = ~unstable_grains(system)
        rattlers = int((~keep).sum())
        if rattlers == 0:
            break
        # the grains that cannot rest (rattlers: on fewer contacts than they need, in a cage of
        # grains at rest; in 3D some always roll) are taken out; those of the last round are
        # not settled again, and are counted
        system = PRUNED[bed.after_prune](case, system, keep, walls, lo, hi, periodic)
    if not settled:
        raise CaseError(f"the bed did not come to rest (max grain speed "
                           f"{system.speeds().max(initial=0.0):.3g} m/s > bed.rest_speed = "
                           f"{bed.rest_speed:g}) within bed.max_time = {bed.max_time:g} s: "
                           "raise bed.max_time or bed.settling_damping")
    out = system.grains
    out.vel[:] = 0.0
    out.omega[:] = 0.0
    system.forces_current = False
    system.prepare()  # forces and springs of the state as it is kept (at rest)
    result = SettledBed(system.state_arrays(), porosity(out, lo, hi, dim, d50),
                        deposition_time + system.time, False, rattlers_removed=rattlers)
    if bed.cache:
        result.cache_path = store_cached(key, result)
    return result


def rebuilt_from_positions(case, system, keep, walls, lo, hi, periodic):
    """A deposition system of the grains of `system` marked in `keep`, at rest."""
    g = system.grains
    if not keep.any():
        raise CaseError("the bed deposition kept no grain (none came to rest below the "
                        f"bed's top within bed.max_time = {case.bed.max_time:g} s): raise "
                        "bed.max_time")
    grains = Grains.spheres(g.pos[keep], g.radius[keep], case.grains.density)
    return grain_system(case, grains, walls, lo, hi, periodic=periodic, deposition=True)


def kept_with_state(case, system, keep, walls, lo, hi, periodic):
    """A deposition system of the grains of `system` marked in `keep`, each with its state
    (velocity, springs to the grains kept) as it was."""
    state = system.state_arrays()
    check_rows_per_grain(state, len(system.grains))
    kept = {name: np.ascontiguousarray(v[keep]) for name, v in state.items()}
    out = grain_system(case, Grains.from_persistent(kept), walls, lo, hi, periodic=periodic,
                       deposition=True)
    out.restore(kept, {})
    return out


#: bed.after_prune: how the grains kept after a pruning round go on
PRUNED = {"resettle": rebuilt_from_positions, "carry-state": kept_with_state}


def _damped_then_held(case, system) -> bool:
    """Bring a (re)built bed to rest with the deposition damping first, then hold it at rest for
    bed.rest_hold with the case's own laws only; the rattlers (unstable_grains) are not waited
    for. The damping only shortens the way to the same kind of state: without it the whole bed
    rang for seconds of simulated time before every grain was below bed.rest_speed
    (docs/performance.md)."""
    bed = case.bed
    own_laws = system.params
    system.params = own_laws._replace(global_damping=bed.settling_damping)
    settle(system, bed.rest_speed, bed.max_time, 0.0, True, label=_label(case, "damped settle"))
    system.params = own_laws
    return settle(system, bed.rest_speed, bed.max_time, bed.rest_hold, True,
                  label=_label(case, "rest hold"))


def _label(case, phase: str) -> str | None:
    """A progress label for the bed's settling phases, when the case shows progress."""
    return phase if case.output.progress else None


def _rain(case, lo, hi, walls, periodic):
    """Grains rained from a lattice into [lo, hi] and settled with the deposition damping."""
    gr, bed = case.grains, case.bed
    rng = np.random.default_rng(gr.seed)
    spacing = gr.largest_diameter * (1.0 + bed.initial_gap)
    top = lo[2] + fill_height(hi[2] - lo[2], spacing, gr.diameter, case.case.dim)
    pts = start_lattice(lo, (hi[0], hi[1], top), spacing, case.case.dim, bed.jitter * gr.diameter,
                        rng)
    grains = Grains.spheres(pts, draw_radii(len(pts), gr.diameter, gr.diameter_spread, rng),
                            gr.density)
    system = grain_system(case, grains, walls, lo, (hi[0], hi[1], top), bed.settling_damping,
                          periodic, deposition=True)
    return system, settle(system, bed.rest_speed, bed.max_time, label=_label(case, "deposition"))


def _rain_tiled(case, lo, hi, walls, periodic, tile):
    """A long bed: a tile of length `tile`, periodic along x, is deposited (and cached) like any
    bed, repeated along x to the bed's length, and the grains cut by the end walls are removed;
    the caller then settles the whole bed with its walls."""
    tile_hi = np.array([lo[0] + tile, hi[1], hi[2]])
    tile_walls = PlaneWalls()
    for name, point, normal in zip(walls.names, walls.point_ref, walls.normal):
        if abs(normal[0]) < 0.5:  # keep the floor (and y walls), drop the x walls
            tile_walls.add(name, point, normal)
    tile_bed = deposit_bed(case, lo, tile_hi, tile_walls, [True, periodic[1], periodic[2]])
    g = tile_bed.grains
    copies = int(np.ceil((hi[0] - lo[0]) / tile))
    pos = np.vstack([g.pos + np.array([k * tile, 0.0, 0.0]) for k in range(copies)])
    radius = np.tile(g.radius, copies)
    inside = (pos[:, 0] - radius >= lo[0]) & (pos[:, 0] + radius <= hi[0])
    grains = Grains.spheres(pos[inside], radius[inside], case.grains.density)
    system = grain_system(case, grains, walls, lo, hi, periodic=periodic, deposition=True)
    return system, tile_bed.settle_time


def _region(case, length, height, depth):
    dim = case.case.dim
    return np.array([0.0, 0.0, 0.0]), np.array([length, depth if dim == 3 else 0.0, height])


def build_grain_impact(case) -> GrainScene:
    geo: GrainImpactGeometry = case.geometry
    r = 0.5 * case.grains.diameter
    grains = Grains.spheres([[0.0, 0.0, r + geo.drop_height]], [r], case.grains.density,
                            vel=[[0.0, 0.0, -geo.impact_speed]])
    walls = PlaneWalls()
    walls.add("floor", (0, 0, 0), (0, 0, 1))
    size = max(geo.drop_height * 2, 20 * r)
    return GrainScene(grain_system(case, grains, walls, (-size, -size, 0.0), (size, size, size)))


def build_incline(case) -> GrainScene:
    geo: InclineGeometry = case.geometry
    r = 0.5 * case.grains.diameter
    normal = np.array(geo.normal)
    grains = Grains.spheres([r * normal], [r], case.grains.density)
    walls = PlaneWalls()
    walls.add("slope", (0, 0, 0), normal)
    size = 2.0  # the grain slides at most a few metres in a test run
    return GrainScene(grain_system(case, grains, walls, (-size, -size, -size), (size, size, size)))


def build_column_collapse(case) -> GrainScene:
    geo: ColumnCollapseGeometry = case.geometry
    lo, hi = _region(case, geo.column_width, geo.column_height, geo.channel_depth)
    channel_hi = np.array([geo.channel_length, hi[1], geo.column_height])
    # deposited between walls at 0 and L0; then the far wall closes the channel instead
    return _settled_scene(case, lo, hi, channel_hi)


def build_bed(case) -> GrainScene:
    geo: BedGeometry = case.geometry
    lo, hi = _region(case, geo.bed_length, geo.bed_height, geo.bed_depth)
    return _settled_scene(case, lo, hi, hi)


def _settled_scene(case, lo, hi, run_hi) -> GrainScene:
    """A bed deposited in the walled box [lo, hi], run in the walled box [lo, run_hi]."""
    dim = case.case.dim
    bed = deposit_bed(case, lo, hi, box_walls(lo, hi, dim))
    walls = box_walls(lo, run_hi, dim)
    return GrainScene(restored_system(case, bed, walls, lo, run_hi), bed_info(bed, dim))


def restored_system(case, bed: SettledBed, walls, lo, hi, periodic=None) -> GrainSystem:
    """A system holding the settled bed with its contact springs, at time 0."""
    system = grain_system(case, bed.grains, walls, lo, hi, periodic=periodic)
    system.restore(bed.state, {})
    return system


def bed_info(bed: SettledBed, dim: int) -> dict:
    return {"porosity": bed.porosity, "porosity_range": list(POROSITY_RANGE[dim]),
            "settle_time": bed.settle_time, "bed_from_cache": bed.from_cache,
            "bed_cache": bed.cache_path, "n_grains": len(bed.grains),
            "bed_rattlers_removed": bed.rattlers_removed}


def resting_wall_contacts(system) -> np.ndarray:
    """(grains, walls): whether the system's state holds a contact of the grain on the wall
    (a contact age > 0); none for a system without wall contacts."""
    held = np.zeros((len(system.grains), len(system.walls)), bool)
    contacts = getattr(system, "wall_contacts", None)
    if contacts is not None:
        held[:] = contacts.dense()[1] > 0.0
    return held


def check_wall_overlaps(system, tolerance: float = WALL_OVERLAP_TOLERANCE) -> None:
    """Refuse a start where a grain cuts into a wall by more than `tolerance` of its radius (a
    grain region that the walls intersect): the first contact force would throw it out. A
    contact that the grain's restored state holds on that wall (a settled bed's grain pressed
    onto its floor by the grains above, whose wall springs carry over by name) is the state
    it rests in, not an intersection: a 3D bed of 6 mm grains 0.085 m deep pressed 10 of its
    grains more than 5% of their radius into the floor (session 21)."""
    g = system.grains
    w = system.walls
    if len(w) == 0 or len(g) == 0:
        return
    overlaps = wall_overlaps(g.pos, g.radius, w.point, w.normal, w.lo, w.hi)
    held = resting_wall_contacts(system)
    for k, name in enumerate(w.names):
        overlap = overlaps[:, k]
        bad = (overlap > tolerance * g.radius) & (overlap < 2.0 * g.radius) & ~held[:, k]
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise CaseError(f"geometry: {int(bad.sum())} grain(s) overlap the wall '{name}' at "
                            f"the start (grain {int(g.pid[i])} at "
                            f"{np.round(g.pos[i], 6).tolist()} by {overlap[i]:.3g} m): the grain "
                            "region and the walls intersect; change the geometry keys so that "
                            "the grains lie inside the walls")

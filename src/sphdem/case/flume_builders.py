"""Builders of the flume cases (wall-jet, reservoir-flushing): the water and its boundary (a
Scene) and the sand (a GrainScene). x = 0 is the reservoir's back wall, z = 0 the reservoir and
downstream floor; docs/cases.md draws both."""
import numpy as np

from ..dem.packing import draw_radii
from ..dem.system import check_rows_per_grain
from ..dem.walls import PlaneWalls
from ..motion import LinearLift
from ..state import Grains
from .builders import (DOMAIN_HEADROOM, Scene, assemble_scene, case_sound_speed,
                       hydrostatic_fluid, saturated_bed)
from .flume_layout import FlumeLayout
from .flume_schema import ReservoirFlushingGeometry, WallJetGeometry
from .grain_builders import GrainScene, bed_info, box_walls, deposit_bed, grain_system
from .lattice import fill_box

#: inflow grains sit on a row lattice this many largest diameters apart (room, no overlap)
INFLOW_SPACING = 1.05


def _side_walls(case, lay: FlumeLayout, z_lo, z_hi):
    """3D: the two walls along the flume at y < 0 and y > depth."""
    if case.case.dim == 2:
        return np.zeros((0, 3))
    dx, t = case.sph.dx, lay.thick
    return np.vstack([fill_box((-t, -t, z_lo), (lay.end_x, 0.0, z_hi), dx, 3),
                      fill_box((-t, lay.depth, z_lo), (lay.end_x, lay.depth + t, z_hi), dx, 3)])


def _drains(lay: FlumeLayout) -> list:
    """The open end's drains: the last wall_layers columns of the floor below its top, and for
    the wall jet the hollow under the tail floor past the pit. Water there has gone over the
    end's edge (it falls beside the floor's last column, or slips under it): it has left."""
    t, far = lay.thick, np.inf
    drains = [(np.array([lay.end_x - t, -far, -far]), np.array([far, far, 0.0]))]
    if lay.pit_floor < 0.0:
        drains.append((np.array([lay.bed_end + t, -far, -far]), np.array([far, far, -t])))
    return drains


def _flume_scene(case, lay, fluid, surface_z, walls, gate, motions, probes,
                 pores=None) -> Scene:
    """The flume's water (hydrostatic under surface_z), with the pore water of a saturated bed
    (`pores`, hydrostatic under the bed's top z = 0) when there is one."""
    g = case.geometry
    c0 = case_sound_speed(case, g.water_column)
    rho = hydrostatic_fluid(fluid, surface_z, case, c0)
    if pores is not None and len(pores):
        rho = np.concatenate([rho, hydrostatic_fluid(pores, 0.0, case, c0)])
        fluid = np.vstack([fluid, pores])
    parts = assemble_scene(case, fluid, rho, walls, gate)
    t = lay.thick
    lo = np.array([-t, -t if case.case.dim == 3 else 0.0, lay.pit_floor - t])
    hi = np.array([lay.end_x, lay.depth + t if case.case.dim == 3 else 0.0,
                   g.flume_height * (1 + DOMAIN_HEADROOM)])
    return Scene(parts, lo, hi, np.zeros(3, bool), ["x+"], g.water_column, c0, motions,
                 probes=probes, drains=_drains(lay))


def wall_jet_fluid(case) -> Scene:
    """Water behind the gate; boundary particles for the reservoir, the gate (lifted by
    gate_lift_height), the floor, the sand pit under the bed and the tail floor to the open
    end."""
    g: WallJetGeometry = case.geometry
    dim, dx = case.case.dim, case.sph.dx
    lay = FlumeLayout(case)
    t, d = lay.thick, lay.depth
    fluid = fill_box((0, 0, 0), (g.reservoir_length, d, g.water_depth), dx, dim)
    pit = lay.pit_floor
    walls = np.vstack([
        fill_box((-t, 0, -t), (lay.bed_start, d, 0.0), dx, dim),  # reservoir floor, apron
        fill_box((-t, 0, 0.0), (0.0, d, g.flume_height), dx, dim),  # back wall
        fill_box((lay.bed_start - t, 0, pit - t), (lay.bed_start, d, -t), dx, dim),  # pit sides
        fill_box((lay.bed_end, 0, pit - t), (lay.bed_end + t, d, -t), dx, dim),
        fill_box((lay.bed_start, 0, pit - t), (lay.bed_end, d, pit), dx, dim),  # pit floor
        fill_box((lay.bed_end, 0, -t), (lay.end_x, d, 0.0), dx, dim),  # tail floor
        _side_walls(case, lay, pit - t, g.flume_height)])
    gate = fill_box((g.reservoir_length, 0, 0.0), (g.reservoir_length + t, d, g.flume_height),
                    dx, dim)
    motions = {0: LinearLift(g.gate_lift_height, g.gate_lift_duration)}
    pores = fill_box((lay.bed_start, 0, pit), (lay.bed_end, d, 0.0), dx, dim) \
        if saturated_bed(case) else None  # the pit's sand, saturated up to its top
    return _flume_scene(case, lay, fluid, g.water_depth, walls, gate, motions, {}, pores)


def flushing_fluid(case) -> Scene:
    """Water over the reservoir's sand layer, released at t = 0 (the gate opens at once: it is
    not there), over a floor that runs on to the open end."""
    g: ReservoirFlushingGeometry = case.geometry
    dim, dx = case.case.dim, case.sph.dx
    lay = FlumeLayout(case)
    t, d = lay.thick, lay.depth
    top = g.sediment_height + g.water_depth
    bottom = 0.0 if saturated_bed(case) else g.sediment_height  # the water fills the sand's pores
    fluid = fill_box((0, 0, bottom), (g.reservoir_length, d, top), dx, dim)
    walls = np.vstack([fill_box((-t, 0, -t), (lay.end_x, d, 0.0), dx, dim),
                       fill_box((-t, 0, 0.0), (0.0, d, g.flume_height), dx, dim),
                       _side_walls(case, lay, -t, g.flume_height)])
    return _flume_scene(case, lay, fluid, top, walls, None, {}, {})


# ---- grains --------------------------------------------------------------------------------
def _flume_walls(case, lay: FlumeLayout, gate: bool) -> PlaneWalls:
    """The grains' walls. The names of the bed's deposition box (floor, x-, x+, y-, y+) are
    kept for the walls that continue it, so the bed's wall springs carry over."""
    g = case.geometry
    walls = PlaneWalls()
    # solid=True: the face of a solid, which the water's guard keeps it out of (not the gate,
    # a thin plate with water on both sides, nor the trap, which the water passes)
    if isinstance(g, WallJetGeometry):
        walls.add("floor", (0, 0, lay.pit_floor), (0, 0, 1), solid=True)  # the pit's floor
        walls.add("x-", (lay.bed_start, 0, 0), (1, 0, 0), hi=(np.inf, np.inf, 0.0), solid=True)
        walls.add("x+", (lay.bed_end, 0, 0), (-1, 0, 0), hi=(np.inf, np.inf, 0.0), solid=True)
        walls.add("reservoir-floor", (0, 0, 0), (0, 0, 1), hi=(lay.bed_start, np.inf, np.inf),
                  solid=True)
        walls.add("tail-floor", (0, 0, 0), (0, 0, 1), lo=(lay.bed_end, -np.inf, -np.inf),
                  solid=True)
        walls.add("back", (0, 0, 0), (1, 0, 0), solid=True)
        if gate:
            walls.add("gate", (lay.gate_x, 0, 0), (-1, 0, 0), lo=(-np.inf, -np.inf, 0.0),
                      motion=LinearLift(g.gate_lift_height, g.gate_lift_duration))
    else:
        walls.add("floor", (0, 0, 0), (0, 0, 1), solid=True)
        walls.add("x-", (0, 0, 0), (1, 0, 0), solid=True)
    walls.add("trap", (lay.end_x, 0, 0), (-1, 0, 0))  # a sediment trap: the water passes
    if case.case.dim == 3:
        walls.add("y-", (0, 0, 0), (0, 1, 0), solid=True)
        walls.add("y+", (0, lay.depth, 0), (0, -1, 0), solid=True)
    return walls


def remap_walls(state: dict, old_names, new_names) -> dict:
    """A saved grain state with its wall springs moved to the columns of the walls of the same
    name; springs on walls that are gone are dropped."""
    out = dict(state)
    n = len(state["pos"])
    for key in ("wall_shear", "wall_contact_age"):
        old = state[key]
        new = np.zeros((n, len(new_names)) + old.shape[2:])
        for j, name in enumerate(new_names):
            if name in old_names:
                new[:, j] = old[:, list(old_names).index(name)]
        out[key] = new
    return out


def merge_states(a: dict, b: dict) -> dict:
    """Two grain states as one: b's grains after a's, with new ids and the contact tables
    padded to the wider of the two."""
    check_rows_per_grain(a, len(a["pos"]))
    check_rows_per_grain(b, len(b["pos"]))
    out = {}
    for key, first in a.items():
        second = b[key]
        if key == "pid":
            second = second + first.max(initial=-1) + 1
        if first.ndim >= 2 and first.shape[1:] != second.shape[1:]:
            width = max(first.shape[1], second.shape[1])
            first, second = (np.pad(x, [(0, 0), (0, width - x.shape[1])]
                                    + [(0, 0)] * (x.ndim - 2)) for x in (first, second))
        out[key] = np.concatenate([first, second])
    return out


def inflow_grains(case, lay: FlumeLayout) -> Grains | None:
    """Sec. 4's sediment-laden inflow: alpha_s0 x the reservoir water's volume (per slab
    thickness in 2D) in grains of inflow.diameter (default d50 with its spread), on rows along
    the reservoir floor from the gate back, the last row partly filled at seeded random sites."""
    alpha = case.inflow.alpha_s0
    if alpha <= 0.0:
        return None
    g: WallJetGeometry = case.geometry
    gr = case.grains
    diameter, spread = (gr.diameter, gr.diameter_spread) if case.inflow.diameter is None \
        else (case.inflow.diameter, 0.0)
    largest = diameter * (1.0 + spread)
    slab = case.coupling.slab_thickness or gr.diameter
    extent_y = lay.depth if case.case.dim == 3 else slab
    count = int(round(alpha * g.reservoir_length * g.water_depth * extent_y
                      / (np.pi * diameter**3 / 6.0)))
    spacing = INFLOW_SPACING * largest
    ys = np.arange(0.5, int(lay.depth / spacing)) * spacing if case.case.dim == 3 else [0.0]
    rng = np.random.default_rng(gr.seed + 1)
    sites, k = [], 0
    while sum(len(s) for s in sites) < count:
        # rows of a hexagonal stack: odd rows sit in the gaps of the row below
        xs = np.arange(0.5 + 0.5 * (k % 2), int(g.reservoir_length / spacing) - 0.5 * (k % 2))
        row = np.array([(x * spacing, y, 0.5 * largest + k * spacing * np.sqrt(3.0) / 2.0)
                        for x in xs for y in ys])
        missing = count - sum(len(s) for s in sites)
        if missing < len(row):
            row = row[np.sort(rng.choice(len(row), missing, replace=False))]
        sites.append(row)
        k += 1
    pos = np.vstack(sites)
    return Grains.spheres(pos, draw_radii(len(pos), diameter, spread, rng), gr.density)


def flume_grains(case) -> GrainScene:
    """The sand bed, deposited (and cached) in its own walled box, restored into the flume's
    walls; with the inflow layer behind the gate for the wall jet."""
    g = case.geometry
    dim = case.case.dim
    lay = FlumeLayout(case)
    top = 0.0 if isinstance(g, WallJetGeometry) else g.sediment_height
    lo = np.array([lay.bed_start, 0.0, lay.pit_floor])
    hi = np.array([lay.bed_end, lay.depth, top])
    box = box_walls(lo, hi, dim)
    bed = deposit_bed(case, lo, hi, box)
    inflow = inflow_grains(case, lay) if isinstance(g, WallJetGeometry) else None
    walls = _flume_walls(case, lay, gate=inflow is not None)
    state = remap_walls(bed.state, box.names, walls.names)
    run_lo = np.array([0.0, 0.0, lay.pit_floor])
    run_hi = np.array([lay.end_x, lay.depth, g.flume_height])
    if inflow is not None:
        layer = grain_system(case, inflow, walls, run_lo, run_hi)
        layer.prepare()  # its contact lists exist (empty until a first build)
        state = merge_states(state, layer.state_arrays())
        grains = Grains.from_persistent(state)
    else:
        grains = bed.grains
    system = grain_system(case, grains, walls, run_lo, run_hi)
    system.restore(state, {})
    if set(box.names) - set(walls.names) or inflow is not None:
        system.forces_current = False  # a wall is gone (the gate), or new grains: recompute
    info = bed_info(bed, dim)
    info.update(bed_top=top, bed_floor=lay.pit_floor, bed_x_range=[lay.bed_start, lay.bed_end],
                inflow_grains=0 if inflow is None else len(inflow))
    return GrainScene(system, info)

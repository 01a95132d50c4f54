"""Builders of the coupled verification cases: the water (a Scene) and the grains (a GrainScene)."""
import numpy as np

from ..coupling.laws import ergun_permeability, kozeny_carman_permeability, sauter_diameter
from ..dem.packing import draw_radii
from ..dem.walls import PlaneWalls
from ..state import FIXED_GRAIN, FLUID, Grains, SphParticles
from .builders import (DOMAIN_HEADROOM, Scene, assemble_scene, case_sound_speed,
                       closed_periodic_box, densities_at, hydrostatic_fluid, saturated_bed,
                       tank_scene)
from .lattice import fill_box
from .coupled_schema import (HinderedSettlingGeometry, SeepageGeometry, SettlingGrainGeometry,
                             StillWaterBedGeometry, seepage_acceleration)
from .grain_builders import (GrainScene, bed_info, box_walls, deposit_bed, grain_system,
                             restored_system)
from .schema_base import CaseError

#: suspension lattice spacing in grain diameters: room to jitter without overlaps
SUSPENSION_SPACING = 1.1


def settling_fluid(case):
    g: SettlingGrainGeometry = case.geometry
    return tank_scene(case, g.tank_width, g.tank_depth, 0.0, g.water_height,
                      g.tank_height or 1.2 * g.water_height, "p_bottom")


def settling_grains(case) -> GrainScene:
    g: SettlingGrainGeometry = case.geometry
    dim = case.case.dim
    depth = g.tank_depth if dim == 3 else 0.0
    r = 0.5 * case.grains.diameter
    grains = Grains.spheres([[0.5 * g.tank_width, 0.5 * depth, g.release_height]], [r],
                            case.grains.density)
    top = g.tank_height or 1.2 * g.water_height
    lo, hi = (0.0, 0.0, 0.0), (g.tank_width, depth, top)
    return GrainScene(grain_system(case, grains, box_walls(lo, hi, dim), lo, hi))


def hindered_fluid(case):
    g: HinderedSettlingGeometry = case.geometry
    return closed_periodic_box(case, g.box_width, g.box_depth, g.box_height, g.walls)


def suspension_count(case) -> int:
    """Grains for the volume fraction phi: phi x the slab volume W H_s t (2D) or the box volume
    W D H_s (3D), over the mean grain volume."""
    g: HinderedSettlingGeometry = case.geometry
    d = case.grains.diameter
    slab = case.coupling.slab_thickness or d
    extent_y = g.box_depth if case.case.dim == 3 else slab
    volume = g.box_width * extent_y * g.box_height * g.suspension_height
    return int(round(g.volume_fraction * volume / (np.pi * d**3 / 6.0)))


def hindered_grains(case) -> GrainScene:
    """Grains on random sites of a lattice (spacing SUSPENSION_SPACING largest diameters) that
    fills the suspension's height, each jittered inside its own cell: uniform, seeded, no
    overlaps."""
    g: HinderedSettlingGeometry = case.geometry
    dim = case.case.dim
    gr = case.grains
    rng = np.random.default_rng(gr.seed)
    spacing = SUSPENSION_SPACING * gr.largest_diameter
    depth = g.box_depth if dim == 3 else 0.0
    axes = [np.arange(0.5, int(g.box_width / spacing)) * spacing]
    if dim == 3:
        axes.append(np.arange(0.5, int(depth / spacing)) * spacing)
    axes.append(np.arange(0.5, int(g.box_height * g.suspension_height / spacing)) * spacing)
    mesh = np.meshgrid(*axes, indexing="ij")
    sites = np.zeros((mesh[0].size, 3))
    for slot, axis in enumerate([0, 1, 2] if dim == 3 else [0, 2]):
        sites[:, axis] = mesh[slot].ravel()
    wanted = suspension_count(case)
    if wanted > len(sites):
        raise CaseError(f"geometry.volume_fraction = {g.volume_fraction} needs {wanted} grains "
                        f"but only {len(sites)} fit without overlap: lower it or raise "
                        "geometry.suspension_height")
    chosen = sites[rng.choice(len(sites), size=wanted, replace=False)]
    radius = draw_radii(wanted, gr.diameter, gr.diameter_spread, rng)
    room = 0.5 * spacing - radius
    for axis in ([0, 1, 2] if dim == 3 else [0, 2]):
        chosen[:, axis] += rng.uniform(-1.0, 1.0, wanted) * room
    grains = Grains.spheres(chosen, radius, gr.density)
    walls = PlaneWalls()
    if g.walls:
        walls.add("floor", (0, 0, 0), (0, 0, 1))
        walls.add("lid", (0, 0, g.box_height), (0, 0, -1))
    lo, hi = (0.0, 0.0, 0.0), (g.box_width, depth, g.box_height)
    system = grain_system(case, grains, walls, lo, hi, periodic=[True, dim == 3, not g.walls])
    return GrainScene(system, {"n_grains": wanted, "volume_fraction": g.volume_fraction})


def still_bed_fluid(case):
    """Still water over the bed; a saturated bed's pore water continues it down to the floor
    (beyond water_length, pore water at rest up to the bed's top)."""
    g: StillWaterBedGeometry = case.geometry
    saturated = saturated_bed(case)
    bottom = 0.0 if saturated else g.bed_height
    scene = tank_scene(case, g.tank_width, g.tank_depth, bottom, g.bed_height + g.water_depth,
                       g.bed_height + 1.2 * g.water_depth, "p_bed", g.water_length)
    if saturated and g.water_length is not None and g.water_length < g.tank_width:
        dim = case.case.dim
        depth = g.tank_depth if dim == 3 else 0.0
        pores = fill_box((g.water_length, 0, 0), (g.tank_width, depth, g.bed_height),
                         case.sph.dx, dim)
        rho = hydrostatic_fluid(pores, g.bed_height, case, scene.sound_speed)
        rho0 = case.fluid.rest_density
        scene.particles.append(SphParticles.from_arrays(
            pores, np.zeros_like(pores), rho, np.full(len(pores), rho0 * case.sph.dx ** dim),
            np.full(len(pores), FLUID, dtype=np.int8)))
    return scene


def still_bed_grains(case) -> GrainScene:
    g: StillWaterBedGeometry = case.geometry
    dim = case.case.dim
    depth = g.tank_depth if dim == 3 else 0.0
    lo = np.zeros(3)
    hi = np.array([g.tank_width, depth, g.bed_height])
    bed = deposit_bed(case, lo, hi, box_walls(lo, hi, dim))
    run_hi = np.array([g.tank_width, depth, g.bed_height + 1.2 * g.water_depth])
    system = restored_system(case, bed, box_walls(lo, run_hi, dim), lo, run_hi)
    info = bed_info(bed, dim)
    info["bed_top"] = g.bed_height
    return GrainScene(system, info)


def seepage_fluid(case) -> Scene:
    """The permeameter's water: the column and the layer's pores on the lattice, at t = 0 at
    the steady seepage pressure, hydrostatic in the column and falling linearly through the
    layer to 0 at the permeable floor (Darcy's P = rho0 g h0 z / L for a uniform layer). No
    boundary particle anywhere: periodic along x (and y), open below, and the water that falls
    past z = -drop leaves through the outflow face."""
    g: SeepageGeometry = case.geometry
    dim, dx = case.case.dim, case.sph.dx
    depth = g.column_depth if dim == 3 else 0.0
    top = g.bed_height + g.water_height
    acceleration = seepage_acceleration(case)
    weight = case.fluid.rest_density * acceleration
    c0 = case_sound_speed(case, top, acceleration=acceleration)
    pts = fill_box((0.0, 0.0, 0.0), (g.column_width, depth, top), dx, dim)
    z = pts[:, 2]
    pressure = np.where(z >= g.bed_height, weight * (top - z),
                        weight * g.water_height * z / g.bed_height)
    parts = assemble_scene(case, pts, densities_at(pressure, case, c0), np.zeros((0, 3)))
    lo = np.array([0.0, 0.0, -g.drop])
    hi = np.array([g.column_width, depth, top * (1.0 + DOMAIN_HEADROOM)])
    return Scene(parts, lo, hi, np.array([True, dim == 3, False]), ["z-"], top, c0,
                 body_force=np.array([0.0, 0.0, -g.body_force]))


def seepage_grains(case) -> GrainScene:
    """The sand layer: grains deposited on the floor z = 0 in the periodic column (cached like
    every bed), fixed or free (geometry.bed_grains). The floor is the grains' only wall and is
    not solid: the water passes it. The info holds the layer's porosity, its Sauter diameter
    and its Ergun and Kozeny-Carman permeabilities."""
    g: SeepageGeometry = case.geometry
    dim = case.case.dim
    depth = g.column_depth if dim == 3 else 0.0
    periodic = [True, dim == 3, False]
    lo = np.zeros(3)
    hi = np.array([g.column_width, depth, g.bed_height])
    floor = PlaneWalls()
    floor.add("floor", lo, (0.0, 0.0, 1.0))
    bed = deposit_bed(case, lo, hi, floor, periodic)
    run_hi = np.array([g.column_width, depth, (g.bed_height + g.water_height) * 1.2])
    system = restored_system(case, bed, floor, lo, run_hi, periodic)
    if g.bed_grains == "fixed":
        system.grains.kind[:] = FIXED_GRAIN
    info = bed_info(bed, dim)
    d32 = sauter_diameter(system.grains.radius)
    info.update(bed_top=g.bed_height, sauter_diameter=d32,
                permeability_ergun=ergun_permeability(bed.porosity, d32),
                permeability_kozeny_carman=kozeny_carman_permeability(bed.porosity, d32))
    return GrainScene(system, info)

"""Geometry builders: from a validated case to particles, domain and boundary motions."""
from dataclasses import dataclass, field

import numpy as np

from ..motion import LinearLift
from ..sph.eos import default_sound_speed, tait_density, tait_stiffness
from ..state import FLUID, MOVING_WALL, WALL, SphParticles
from .lattice import fill_box, shell
from .schema import Case, ChannelGeometry, DamBreakGeometry, TankGeometry

#: room left above the tank before a particle counts as escaped, as a share of the tank height
DOMAIN_HEADROOM = 1.0


@dataclass
class Scene:
    particles: SphParticles
    domain_lo: np.ndarray
    domain_hi: np.ndarray
    periodic: np.ndarray  # (3,) bool
    outflow_faces: list  # e.g. ["x+"]: leaving there is outflow, elsewhere it is an escape
    water_height: float
    sound_speed: float
    motions: dict = field(default_factory=dict)  # body index -> prescribed motion
    probes: dict = field(default_factory=dict)  # gauge name -> probe point
    body_force: np.ndarray = field(default_factory=lambda: np.zeros(3))  # added to gravity
    # (lo, hi) boxes past an open end: fluid inside one has left the flume, counted as outflow
    drains: list = field(default_factory=list)


def saturated_bed(case) -> bool:
    """The bed's pores start full of water: the averaged model with coupling.bed_water =
    'saturated' (the paper's water cannot enter a bed)."""
    return case.coupling.model == "averaged" and case.coupling.bed_water == "saturated"


def densities_at(pressure, case, sound_speed):
    """The water's density at each pressure, by the inverse Tait law (Eq. 18)."""
    rho0 = case.fluid.rest_density
    b = tait_stiffness(sound_speed, rho0, case.fluid.eos_exponent)
    return np.array([tait_density(pi, rho0, b, case.fluid.eos_exponent, 0.0) for pi in pressure])


def hydrostatic_fluid(pts, surface_z, case, sound_speed):
    g = abs(case.gravity.z)
    p = case.fluid.rest_density * g * np.clip(surface_z - pts[:, 2], 0.0, None)
    return densities_at(p, case, sound_speed)


def assemble_scene(case, fluid_pts, fluid_rho, walls, moving=None):
    """walls: array of fixed boundary points; moving: array of gate points (or None)."""
    dim = case.case.dim
    dx = case.sph.dx
    rho0 = case.fluid.rest_density
    moving = np.zeros((0, 3)) if moving is None else moving
    pos = np.vstack([fluid_pts, walls, moving])
    n_f, n_w, n_m = len(fluid_pts), len(walls), len(moving)
    kind = np.concatenate([np.full(n_f, FLUID), np.full(n_w, WALL), np.full(n_m, MOVING_WALL)])
    rho = np.concatenate([fluid_rho, np.full(n_w + n_m, rho0)])
    mass = np.full(len(pos), rho0 * dx**dim)
    body = np.where(kind == MOVING_WALL, 0, -1)
    return SphParticles.from_arrays(pos, np.zeros_like(pos), rho, mass, kind, body)


def case_sound_speed(case, height, velocity_scale=0.0, acceleration=None):
    """The case's fluid.sound_speed, or the default rule for a water column of this height
    under this downward acceleration (the case's gravity unless given)."""
    if case.fluid.sound_speed is not None:
        return case.fluid.sound_speed
    if acceleration is None:
        acceleration = case.gravity.z if case.gravity.z else 9.81
    return default_sound_speed(acceleration, height, velocity_scale)


def build_tank(case: Case) -> Scene:
    g: TankGeometry = case.geometry
    return tank_scene(case, g.tank_width, g.tank_depth, 0.0, g.water_height,
                      g.tank_height or 1.2 * g.water_height, "p_bottom")


def tank_scene(case: Case, width, depth, water_bottom, water_top, tank_height,
               probe_name, water_length=None) -> Scene:
    """Still water between water_bottom and water_top in an open tank with its floor at z = 0
    (over x < water_length only, if given); the pressure probe sits at the water's bottom
    centre."""
    dim, dx = case.case.dim, case.sph.dx
    thick = case.sph.wall_layers * dx
    depth = depth if dim == 3 else 0.0
    c0 = case_sound_speed(case, water_top - water_bottom)
    fluid = fill_box((0, 0, water_bottom), (water_length or width, depth, water_top), dx, dim)
    walls = shell((0, 0, 0), (width, depth, tank_height), thick, dx, dim)
    parts = assemble_scene(case, fluid, hydrostatic_fluid(fluid, water_top, case, c0), walls)
    lo = np.array([-thick, -thick if dim == 3 else 0.0, -thick])
    hi = np.array([width + thick, depth + thick if dim == 3 else 0.0,
                   tank_height * (1 + DOMAIN_HEADROOM)])
    probe = np.array([0.5 * (water_length or width), 0.5 * depth, water_bottom])
    return Scene(parts, lo, hi, np.zeros(3, bool), [], water_top - water_bottom, c0,
                 probes={probe_name: probe})


def closed_periodic_box(case: Case, width, depth, height, walls=True) -> Scene:
    """Water filling a box between a floor and a lid, periodic along x (and y in 3D); without
    walls, periodic along z too."""
    dim, dx = case.case.dim, case.sph.dx
    thick = case.sph.wall_layers * dx
    depth = depth if dim == 3 else 0.0
    c0 = case_sound_speed(case, height)
    fluid = fill_box((0, 0, 0), (width, depth, height), dx, dim)
    if walls:
        boundary = np.vstack([fill_box((0, 0, -thick), (width, depth, 0.0), dx, dim),
                              fill_box((0, 0, height), (width, depth, height + thick), dx, dim)])
        rho = hydrostatic_fluid(fluid, height, case, c0)
        lo = np.array([0.0, 0.0, -thick - dx])
        hi = np.array([width, depth, height + thick + dx])
    else:
        boundary = np.zeros((0, 3))
        rho = np.full(len(fluid), case.fluid.rest_density)
        lo = np.zeros(3)
        hi = np.array([width, depth, height])
    parts = assemble_scene(case, fluid, rho, boundary)
    periodic = np.array([True, dim == 3, not walls])
    return Scene(parts, lo, hi, periodic, [], height, c0)


def build_dam_break(case: Case) -> Scene:
    g: DamBreakGeometry = case.geometry
    dim, dx = case.case.dim, case.sph.dx
    thick = case.sph.wall_layers * dx
    depth = g.tank_depth if dim == 3 else 0.0
    tank_h = g.tank_height or 1.2 * g.column_height
    c0 = case_sound_speed(case, g.column_height)
    fluid = fill_box((0, 0, 0), (g.column_width, depth, g.column_height), dx, dim)
    walls = shell((0, 0, 0), (g.tank_length, depth, tank_h), thick, dx, dim)
    outflow = []
    if g.open_end:
        walls = walls[walls[:, 0] < g.tank_length]  # drop the far wall, keep the floor under it
        outflow = ["x+"]
    gate = None
    motions = {}
    if g.gate:
        gate = fill_box((g.column_width, 0, 0), (g.column_width + thick, depth, tank_h), dx, dim)
        motions[0] = LinearLift(g.gate_lift_height, g.gate_lift_duration)
    parts = assemble_scene(case, fluid, hydrostatic_fluid(fluid, g.column_height, case, c0), walls, gate)
    lo = np.array([-thick, -thick if dim == 3 else 0.0, -thick])
    hi = np.array([g.tank_length + (0 if g.open_end else thick),
                   depth + thick if dim == 3 else 0.0, tank_h * (1 + DOMAIN_HEADROOM)])
    return Scene(parts, lo, hi, np.zeros(3, bool), outflow, g.column_height, c0, motions)


def build_channel(case: Case) -> Scene:
    g: ChannelGeometry = case.geometry
    dim, dx = case.case.dim, case.sph.dx
    thick = case.sph.wall_layers * dx
    length = g.length or 16 * dx
    depth = (g.depth or 16 * dx) if dim == 3 else 0.0
    d = g.half_width
    nu = case.fluid.viscosity / case.fluid.rest_density
    u_max = max(g.body_force * d**2 / (2 * nu) if nu > 0 else 0.0, g.wall_speed)
    c0 = case.fluid.sound_speed or 10.0 * max(u_max, np.sqrt(g.body_force * d))
    fluid = fill_box((0, 0, -d), (length, depth, d), dx, dim)
    bottom = fill_box((0, 0, -d - thick), (length, depth, -d), dx, dim)
    top = fill_box((0, 0, d), (length, depth, d + thick), dx, dim)
    rho = np.full(len(fluid), case.fluid.rest_density)
    parts = assemble_scene(case, fluid, rho, np.vstack([bottom, top]))
    # the top wall slides along itself: its particles carry the speed (the ghost velocity's
    # v_w) and stay in place, as the integrators move fluid particles only
    parts.vel[len(fluid) + len(bottom):, 0] = g.wall_speed
    periodic = np.array([True, dim == 3, False])
    lo = np.array([0.0, 0.0, -d - thick - dx])
    hi = np.array([length, depth, d + thick + dx])
    return Scene(parts, lo, hi, periodic, [], 2 * d, c0,
                 body_force=np.array([g.body_force, 0.0, 0.0]))


def empty_scene() -> Scene:
    """No fluid: a grains-only case."""
    none = np.zeros((0, 3))
    parts = SphParticles.from_arrays(none, none, np.zeros(0), np.zeros(0), np.zeros(0, np.int8))
    return Scene(parts, np.zeros(3), np.zeros(3), np.zeros(3, bool), [], 0.0, 0.0)

"""The case sections of the grains: material, contact law, bonds, bed building, and the
geometries of the DEM-only cases. Units are SI; every default is the paper's Table 1 or docs/paper_model.md 3
unless its description says otherwise."""
from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field

from .schema_base import LOOPS, NonNegative, Positive, Section

Fraction = Annotated[float, Field(gt=0, le=1, allow_inf_nan=False)]


class GrainsSection(Section):
    diameter: Positive = Field(0.85e-3, description="d50, the median diameter [m]")
    diameter_spread: Annotated[float, Field(ge=0, lt=0.5)] = Field(
        0.0, description="diameters are uniform in d50 (1 +/- spread); 0: monodisperse")
    density: Positive = Field(2650.0, description="grain density rho_s [kg/m^3]")
    seed: int = Field(1, description="seed of every random draw (sizes, positions)")

    @property
    def smallest_diameter(self) -> float:
        return self.diameter * (1.0 - self.diameter_spread)

    @property
    def largest_diameter(self) -> float:
        return self.diameter * (1.0 + self.diameter_spread)


class BondsSection(Section):
    enabled: bool = Field(False, description="bond the grains that touch when the case starts")
    normal_stiffness: Positive = Field(
        1.0e3, description="bond normal stiffness [N/m]", json_schema_extra=LOOPS)
    shear_stiffness: Positive = Field(
        1.0e3, description="bond shear stiffness [N/m]", json_schema_extra=LOOPS)
    normal_strength: Positive = Field(
        1.0e-3, description="tension that breaks a bond [N]", json_schema_extra=LOOPS)
    shear_strength: Positive = Field(
        1.0e-3, description="shear force that breaks a bond [N]", json_schema_extra=LOOPS)
    tolerance: NonNegative = Field(0.01, description="largest gap still bonded, in d50")


#: the keys of the Hertz-Mindlin law only (left out of a linear bed's cache key, which they
#: do not shape)
HERTZ_KEYS = ("contact", "youngs_modulus", "poisson_ratio", "wall_youngs_modulus",
              "wall_poisson_ratio")
Poisson = Annotated[float, Field(gt=-1, lt=0.5, allow_inf_nan=False)]


class DemSection(Section):
    contact: Literal["linear", "hertz-mindlin"] = Field(
        "linear", description="contact law: 'linear' spring-dashpot (Eqs. 22-23, K^n and K^s) or "
                              "'hertz-mindlin' (from youngs_modulus and poisson_ratio; "
                              "docs/model.md)")
    youngs_modulus: Positive = Field(
        100.0e6, description="hertz-mindlin: the grains' Young's modulus E [Pa] (Table 1)")
    poisson_ratio: Poisson = Field(
        0.3, description="hertz-mindlin: the grains' Poisson ratio nu (Table 1)")
    wall_youngs_modulus: Positive = Field(
        200.0e9, description="hertz-mindlin: the walls' Young's modulus [Pa] (Table 1)")
    wall_poisson_ratio: Poisson = Field(
        0.25, description="hertz-mindlin: the walls' Poisson ratio (Table 1)")
    normal_stiffness: Positive = Field(1.0e3, description="K^n of Eq. 22 [N/m] (Table 1)",
                                       json_schema_extra=LOOPS)
    tangential_stiffness: Positive | None = Field(
        None, description="K^s of Eq. 23 [N/m]; default: K^n (Table 1)")
    restitution: Fraction = Field(0.5, description="e, sets the normal dashpot (docs/paper_model.md 3)")
    normal_damping: NonNegative | None = Field(
        None, description="eta^n [N s/m] given directly; overrides restitution (Table 1: 0)")
    tangential_damping_ratio: NonNegative = Field(
        1.0, description="eta^s / eta^n (Table 1 gives both the same value)",
        json_schema_extra=LOOPS)
    friction: NonNegative = Field(0.6, description="mu, the Coulomb limit of Eq. 23 (Table 1)",
                                  json_schema_extra=LOOPS)
    rolling_friction: NonNegative = Field(
        0.0, description="mu_r of the rolling resistance; 0: off", json_schema_extra=LOOPS)
    limit_damping: bool = Field(
        False, description="never let the normal force pull (clamp at 0)", json_schema_extra=LOOPS)
    rotation: bool = Field(True, description="integrate the spin (Eq. 20); false locks it",
                           json_schema_extra=LOOPS)
    dt_factor: Annotated[float, Field(gt=0, le=1)] = Field(
        0.05, description="dt = dt_factor x the critical step of the contact law: Eq. 35 for "
                          "'linear' (0.05 gives t_c/50), the Rayleigh step for 'hertz-mindlin'")
    dt: Positive | None = Field(
        None, description="a fixed grain step [s]; refused above the critical step")
    substepping: Literal["single", "by-size"] = Field(
        "by-size", description="'single': every grain at dt_factor x the step of the lightest "
                               "grain; 'by-size': the grains finer than dem.fine_diameter take "
                               "their own sub-steps inside the step of the others (r-RESPA, "
                               "dem/substeps.py, docs/model.md); with one size class the two "
                               "are the same")
    fine_diameter: Positive | None = Field(
        None, description="'by-size': the grains below this diameter [m] are the fine class; "
                          "default grains.smallest_diameter (the inflow's fine sand, "
                          "inflow.diameter, among the bed's)")
    skin: Positive = Field(0.15, description="Verlet-list skin, in d50 (docs/performance.md)")
    sleeping: Literal["never", "at-rest"] = Field(
        "never", description="'at-rest': a grain at rest among grains at rest, its fluid force "
                             "steady, is not integrated until a neighbour moves, its contact "
                             "load or fluid force changes, or a moving wall nears "
                             "(dem/sleep.py, docs/model.md); 'never': every grain integrated")
    sleep_speed: Positive = Field(
        1.0e-3, description="'at-rest': |v| and R|omega| below this [m/s] count as at rest")
    wake_speed: Positive = Field(
        2.0e-3, description="'at-rest': a listed partner faster than this [m/s] wakes a sleeper "
                            "at once; at least dem.sleep_speed")
    sleep_time: Positive = Field(0.02, description="'at-rest': time at rest before sleeping [s]")
    wake_force_change: Positive = Field(
        0.1, description="'at-rest': a sleeper wakes when its contacts' elastic normal load "
                         "changes by this fraction of its value at sleep (or of m g, if larger), "
                         "or its fluid force by this fraction of m g")
    sleep_check_every: Annotated[int, Field(ge=1, le=10000)] = Field(
        10, description="'at-rest': grain sub-steps between two sleep checks")
    substeps_per_call: Annotated[int, Field(ge=1, le=10000)] = Field(
        20, description="grain sub-steps per step of a grains-only run (output granularity)")

    def resolved_tangential_stiffness(self) -> float:
        return self.tangential_stiffness or self.normal_stiffness


class BedSection(Section):
    """How a settled bed is built: deposition under gravity, then a rest check."""

    initial_gap: NonNegative = Field(0.1, description="gap between grains before they fall, in d50")
    jitter: NonNegative = Field(0.05, description="random offset of the start lattice, in d50")
    settling_damping: NonNegative = Field(
        20.0, description="a force -c m v with this c [1/s] speeds up deposition only")
    rest_speed: Positive = Field(1.0e-3, description="the bed is settled below this speed [m/s]")
    rest_hold: NonNegative = Field(
        0.02, description="... and must stay below it this long, without the extra damping [s]")
    max_time: Positive = Field(2.0, description="give up if the bed has not settled by then [s]")
    tile_length: NonNegative = Field(
        40.0, description="a bed longer than twice this (in d50) is deposited as a periodic tile "
                          "this long, repeated along x and settled again; 0: never tile")
    after_prune: Literal["resettle", "carry-state"] = Field(
        "resettle", description="once the grains that cannot rest are taken out, the others "
                                "are rebuilt from their positions and settle again "
                                "('resettle', the 2D presets' beds), or keep their velocities "
                                "and springs ('carry-state': the 3D beds, where settling "
                                "again from scratch cost minutes a round)")
    cache: bool = Field(True, description="reuse a bed settled before with the same inputs")


# ---- geometries of the grains-only cases -------------------------------------------------
class GrainImpactGeometry(Section):
    """One grain above a floor, dropped (or thrown) at it."""

    kind: Literal["grain-impact"] = "grain-impact"
    drop_height: Positive = Field(0.005, description="gap between the grain and the floor [m]")
    impact_speed: NonNegative = Field(0.0, description="initial downward speed [m/s]")


class InclineGeometry(Section):
    """One grain at rest on a plane tilted by `angle` about y; the slope descends along +x."""

    kind: Literal["incline"] = "incline"
    angle: Annotated[float, Field(ge=0, lt=90)] = Field(20.0, description="tilt [degrees]")

    @property
    def downslope(self):
        a = math.radians(self.angle)
        return (math.cos(a), 0.0, -math.sin(a))

    @property
    def normal(self):
        a = math.radians(self.angle)
        return (math.sin(a), 0.0, math.cos(a))


class ColumnCollapseGeometry(Section):
    """A settled granular column against the back wall (x = 0), released at t = 0 into a flat
    channel (Lube et al. 2005)."""

    kind: Literal["column-collapse"] = "column-collapse"
    column_width: Positive = Field(0.03, description="L0 [m]")
    column_height: Positive = Field(0.03, description="H0 [m]")
    channel_length: Positive = Field(0.15, description="floor length from the back wall [m]")
    channel_depth: Positive = Field(0.01, description="extent along y (3D only) [m]")


class BedGeometry(Section):
    """A settled sand bed on a flat floor between two end walls (the scour cases' bed)."""

    kind: Literal["bed"] = "bed"
    bed_length: Positive = Field(0.45, description="[m] (Khanpour et al. 2016)")
    bed_height: Positive = Field(0.085, description="[m]")
    bed_depth: Positive = Field(0.01, description="extent along y (3D only) [m]")


DEM_GEOMETRIES = (GrainImpactGeometry, InclineGeometry, ColumnCollapseGeometry, BedGeometry)
DEM_KINDS = tuple(g.model_fields["kind"].default for g in DEM_GEOMETRIES)


def grain_count_estimate(geometry, grains: GrainsSection, dim: int) -> float:
    d = grains.diameter
    if isinstance(geometry, ColumnCollapseGeometry):
        extent = [geometry.column_width, geometry.column_height, geometry.channel_depth]
    elif isinstance(geometry, BedGeometry):
        extent = [geometry.bed_length, geometry.bed_height, geometry.bed_depth]
    else:
        return 1.0
    count = extent[0] * extent[1] / d**2
    if dim == 3:
        count *= extent[2] / d
    return count


def critical_grain_step(dem, radius: float, density: float) -> tuple[float, str]:
    """The critical step of the contact law for a grain of this radius, and its name: Eq. 35
    for the linear law, the Rayleigh step for Hertz-Mindlin."""
    from ..dem.hertz import rayleigh_time_step
    from ..dem.laws import critical_time_step
    from ..state import sphere_mass

    if dem.contact == "hertz-mindlin":
        return (rayleigh_time_step(radius, density, dem.youngs_modulus, dem.poisson_ratio),
                "the Rayleigh time (Li, Xu & Thornton 2005)")
    return critical_time_step(sphere_mass(radius, density), dem.normal_stiffness), "Eq. 35"


def check_dem(case) -> None:
    """Choices that cannot run, with the key to change: a grain step above the critical one;
    a wake speed below the sleep speed; the linear law's fixed dashpot with Hertz-Mindlin."""
    g, dem = case.grains, case.dem
    critical, name = critical_grain_step(dem, 0.5 * g.smallest_diameter, g.density)
    if dem.dt is not None and dem.dt > critical:
        raise ValueError(f"dem.dt = {dem.dt:g} s is above the critical step of {name}, "
                         f"{critical:.3g} s, for the lightest grain: lower dem.dt (or leave it "
                         "out to use dem.dt_factor)")
    if dem.sleeping != "never" and dem.wake_speed < dem.sleep_speed:
        raise ValueError(f"dem.wake_speed = {dem.wake_speed:g} m/s is below dem.sleep_speed = "
                         f"{dem.sleep_speed:g} m/s: a grain at rest would wake its sleeping "
                         "neighbours at once; raise dem.wake_speed to at least dem.sleep_speed")
    if dem.contact == "hertz-mindlin" and dem.normal_damping not in (None, 0.0):
        raise ValueError(f"dem.normal_damping = {dem.normal_damping} is a constant dashpot of "
                         "the linear law: with dem.contact = 'hertz-mindlin' set "
                         "dem.restitution instead (or normal_damping = 0 for no damping)")
    if isinstance(case.geometry, (ColumnCollapseGeometry, BedGeometry)):
        geo = case.geometry
        size = (geo.column_width, geo.column_height) if isinstance(geo, ColumnCollapseGeometry) \
            else (geo.bed_length, geo.bed_height)
        if min(size) < 3 * g.largest_diameter:
            raise ValueError(f"geometry: the grain region {size[0]} x {size[1]} m holds fewer "
                             f"than 3 grains of grains.diameter = {g.diameter} across: enlarge it "
                             "or use smaller grains")
        if isinstance(geo, ColumnCollapseGeometry) and geo.channel_length <= geo.column_width:
            raise ValueError(f"geometry.channel_length ({geo.channel_length}) must exceed "
                             f"geometry.column_width ({geo.column_width})")

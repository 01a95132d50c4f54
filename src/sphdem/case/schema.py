"""The case schema: every parameter with its unit, default and allowed range, in one place.

A case is a TOML file. It is validated here before anything runs; a bad key, type or value is a
`CaseError` whose message names the key and says what is allowed.
"""
from __future__ import annotations

import copy
import math
import tomllib
import warnings
from importlib import resources
from pathlib import Path
from typing import Annotated, Literal, Union

from pydantic import Field, ValidationError, field_validator, model_validator

from .coupled_schema import (COUPLED_GEOMETRIES, COUPLED_KINDS, CouplingSection, check_coupling,
                             SeepageGeometry, check_whole_spacings, coupled_extent,
                             coupled_grain_estimate, seepage_acceleration, water_column)
from .dem_schema import (DEM_GEOMETRIES, DEM_KINDS, BedSection, BondsSection, DemSection,
                         GrainsSection, check_dem, grain_count_estimate)
from .keys import did_you_mean
from .flume_schema import InflowSection, ScourSection, WallJetGeometry
from .schema_base import CaseError, Finite, NonNegative, Positive, Section


#: a case may not ask for more SPH particles than this (a typo in dx is the usual cause)
MAX_PARTICLES = 20_000_000
#: ... and no more grains than this
MAX_GRAINS = 20_000_000
#: c0 must be at least this many times the expected maximum speed (paper, Eq. 18 text)
MACH_FACTOR = 10.0
#: above this CFL number the step limits of Eqs. 36-37 do not keep WCSPH stable
MAX_CFL = 0.5


class CaseInfo(Section):
    name: str = Field("case", min_length=1, description="name of the case")
    dim: Literal[2, 3] = Field(2, description="spatial dimension (2D runs in the x-z plane)")
    description: str = Field(
        "", description="one line on what the case is (shown by `sphdem cases`)")
    preset: str | None = Field(
        None, description="a named set of values from the case file's [presets.NAME] table, "
                          "applied under the --set overrides (e.g. coarse, paper, fine)")


class FluidSection(Section):
    rest_density: Positive = Field(1000.0, description="rho0 [kg/m^3]")
    viscosity: NonNegative = Field(1.0e-3, description="mu0, dynamic (plastic) viscosity [Pa s]")
    sound_speed: Positive | None = Field(
        None, description="c0 [m/s]; default 10 sqrt(2 g H) with H the highest water column")
    eos_exponent: Positive = Field(7.0, description="lambda of the Tait law (Eq. 18)")
    background_pressure: NonNegative = Field(
        0.0, description="P_b added to the Tait pressure [Pa]; for confined flows without a "
                         "free surface")


class SphSection(Section):
    dx: Positive = Field(0.01, description="initial particle spacing L0 [m]")
    h_factor: Positive = Field(1.3, description="h = h_factor * dx, in (1, 1.5]")
    kernel: Literal["cubic", "wendland"] = Field(
        "cubic", description="smoothing kernel W: the cubic spline or the Wendland C2")
    density_diffusion: Literal["fourtakas", "molteni", "none"] = Field(
        "fourtakas", description="density-diffusion term of the continuity equation (delta-SPH)")
    delta: NonNegative = Field(0.1, description="density-diffusion coefficient")
    artificial_viscosity: NonNegative = Field(0.0, description="Monaghan alpha")
    viscous_operator: Literal["morris", "stress", "stress-double-sum", "none"] = Field(
        "morris", description="laminar viscosity: Morris (1997); the stress tensor of Eqs. 5-8, "
        "its Laplacian part in the Morris form (stress) or all of it by the double summation "
        "(stress-double-sum); none")
    pair_viscosity: Literal["arithmetic", "harmonic"] = Field(
        "arithmetic", description="mean of mu_i and mu_j in the Morris term: arithmetic (Morris "
        "1997) or harmonic (Cleary & Monaghan 1999)")
    wall_layers: Annotated[int, Field(ge=1, le=10)] = Field(
        3, description="layers of boundary particles")
    skin: NonNegative = Field(0.1, description="Verlet-list skin as a fraction of the support 2h")
    wall_guard: bool = Field(
        True, description="put water found behind a solid wall face (a floor) back on the face "
        "and stop its motion into it; counted in series.csv (fluid_wall_corrections). Acts on "
        "the flume's walls only")

    @field_validator("h_factor")
    @classmethod
    def _h_factor_range(cls, v):
        if not (1.0 < v <= 1.5):
            raise ValueError(f"must lie in (1, 1.5] (paper Eq. 6 text), got {v}; 1.3 is the default")
        if v < 1.2:
            warnings.warn(f"sph.h_factor = {v} gives few neighbours; 1.3 is recommended",
                          stacklevel=2)
        return v


class RheologySection(Section):
    model: Literal["newtonian", "bingham"] = Field(
        "newtonian", description="Newtonian, or the regularised Bingham fluid of Eqs. 14-15")
    yield_stress_model: Literal["constant", "mohr-coulomb"] = Field(
        "mohr-coulomb", description="how tau_y is set when model = bingham")
    yield_stress: NonNegative = Field(0.0, description="tau_y for the constant model [Pa]")
    regularisation: Annotated[float, Field(gt=0, le=1e6, allow_inf_nan=False)] = Field(
        500.0, description="Papanastasiou m [s], Eq. 15")
    cohesion: NonNegative = Field(0.0, description="c of the Mohr-Coulomb yield stress [Pa]")
    friction_coefficient: NonNegative = Field(0.6, description="tan(phi) of the grains")
    max_viscosity: Positive | None = Field(
        None, description="bound mu_max on the mixture's viscosity (bi-viscous) [Pa s]; none "
        "by default. The viscous step is 0.125 h^2 rho / mu_max")


class TimeSection(Section):
    end: Positive = Field(1.0, description="simulated time to reach [s]")
    cfl: Annotated[float, Field(gt=0, allow_inf_nan=False)] = Field(
        0.1, description="CFL number of Eq. 36-37, at most 0.5 (0.2 is typical)")
    output_interval: Positive = Field(0.05, description="time between series rows and VTK [s]")
    checkpoint_interval: Positive = Field(0.25, description="time between checkpoints [s]")
    scheme: Literal["verlet", "symplectic"] = Field(
        "symplectic", description="Verlet: one rate evaluation per step (DualSPHysics' default); "
                              "symplectic: two, and stable for viscosity-dominated flows")
    dt_floor: Positive = Field(1e-9, description="a step below this stops the run [s]")
    max_steps: Annotated[int, Field(ge=1)] | None = Field(None, description="stop after this many steps")


    @field_validator("cfl")
    @classmethod
    def _cfl_stable(cls, v):
        if v > MAX_CFL:
            raise ValueError(f"must be at most {MAX_CFL} for a stable WCSPH step (Eqs. 36-37), "
                             f"got {v}; 0.2 is typical")
        return v


class RunSection(Section):
    backend: Literal["cpu", "cuda"] = Field(
        "cpu", description="which backend runs the loops: 'cpu' (Numba, parallel threads) or "
                           "'cuda' (numba-cuda, an NVIDIA GPU; the fluid only so far); "
                           "docs/architecture.md, backends")


class OutputSection(Section):
    vtk: bool = Field(
        True, description="write VTK files (vtk/*.vtu and the .pvd index) at each output")
    progress: bool = Field(
        True, description="show progress (a live bar on a terminal, log lines otherwise)")


class Gravity(Section):
    x: Finite = Field(0.0, description="gravity along x [m/s^2]")
    y: Finite = Field(0.0, description="gravity along y (3D) [m/s^2]")
    z: Finite = Field(-9.81, description="gravity along z, upward positive [m/s^2]")


class TankGeometry(Section):
    """A rectangular tank open at the top, filled with still water."""

    kind: Literal["hydrostatic"] = "hydrostatic"
    tank_width: Positive = Field(0.3, description="inner width of the tank along x [m]")
    tank_depth: Positive = Field(0.1, description="extent along y (3D only) [m]")
    water_height: Positive = Field(0.3, description="depth of the still water [m]")
    tank_height: Positive | None = Field(None, description="default: 1.2 x water_height")


class DamBreakGeometry(Section):
    """A water column at the back (x = 0) of a closed tank, released at t = 0."""

    kind: Literal["dam-break"] = "dam-break"
    column_width: Positive = Field(1.0, description="width of the water column along x [m]")
    column_height: Positive = Field(2.0, description="height of the water column [m]")
    tank_length: Positive = Field(4.0, description="inner length of the tank along x [m]")
    tank_height: Positive | None = Field(None, description="default: 1.2 x column_height")
    tank_depth: Positive = Field(0.1, description="extent along y (3D only) [m]")
    gate: bool = Field(False, description="hold the column behind a gate at x = column_width")
    gate_lift_height: Positive = Field(0.05, description="the gate rises by this much [m]")
    gate_lift_duration: Positive = Field(0.05, description="... over this time [s]")
    open_end: bool = Field(False, description="no wall at x = tank_length: water leaving there "
                                              "is removed and counted as outflow")


class ChannelGeometry(Section):
    """Plane channel between walls at z = -d and z = +d, periodic along x (and y in 3D),
    driven by a body force along x, or by the top wall sliding along x (Couette start-up)."""

    kind: Literal["channel"] = "channel"
    half_width: Positive = Field(0.5, description="half the distance d between the walls [m]")
    length: Positive | None = Field(None, description="periodic length; default 16 dx")
    depth: Positive | None = Field(None, description="periodic extent along y in 3D; default 16 dx")
    body_force: NonNegative = Field(1.0, description="driving acceleration F along x [m/s^2]")
    wall_speed: NonNegative = Field(
        0.0, description="speed U of the top wall along x from t = 0 (Couette start-up) [m/s]")

    @model_validator(mode="after")
    def _driven(self):
        if self.body_force == 0.0 and self.wall_speed == 0.0:
            raise ValueError("geometry.body_force and geometry.wall_speed are both 0: the channel "
                             "has nothing to drive it; set one of them above 0")
        return self


Geometry = Annotated[Union[TankGeometry, DamBreakGeometry, ChannelGeometry, *DEM_GEOMETRIES,
                           *COUPLED_GEOMETRIES],
                     Field(discriminator="kind")]


class Case(Section):
    case: CaseInfo = CaseInfo()
    geometry: Geometry = TankGeometry()
    fluid: FluidSection = FluidSection()
    sph: SphSection = SphSection()
    rheology: RheologySection = RheologySection()
    time: TimeSection = TimeSection()
    output: OutputSection = OutputSection()
    run: RunSection = RunSection()
    gravity: Gravity = Gravity()
    grains: GrainsSection = GrainsSection()
    dem: DemSection = DemSection()
    bonds: BondsSection = BondsSection()
    bed: BedSection = BedSection()
    coupling: CouplingSection = CouplingSection()
    inflow: InflowSection = InflowSection()
    scour: ScourSection = ScourSection()

    @model_validator(mode="after")
    def _consistent(self):
        g = self.geometry
        dx = self.sph.dx
        if self.has_grains:
            check_dem(self)
            n = coupled_grain_estimate(g, self.grains.diameter, self.case.dim) \
                if self.is_coupled else grain_count_estimate(g, self.grains, self.case.dim)
            if n > MAX_GRAINS:
                raise ValueError(f"grains.diameter = {self.grains.diameter} gives about {n:.3g} "
                                 f"grains, above the limit of {MAX_GRAINS:.0e}: use larger grains "
                                 "or a smaller region")
        if self.inflow.alpha_s0 > 0 and not isinstance(g, WallJetGeometry):
            raise ValueError(f"inflow.alpha_s0 = {self.inflow.alpha_s0} needs the wall-jet "
                             "geometry (a reservoir behind a gate): leave it at 0")
        if not self.has_fluid:
            return self
        if self.is_coupled:
            check_coupling(self)
        if isinstance(g, TankGeometry):
            _check_contains_water(g.tank_height, g.water_height, "water_height")
            _resolved(g.water_height, dx, "geometry.water_height")
            _resolved(g.tank_width, dx, "geometry.tank_width")
        elif isinstance(g, DamBreakGeometry):
            if g.column_width >= g.tank_length:
                raise ValueError(f"geometry.column_width ({g.column_width}) must be smaller than "
                                 f"geometry.tank_length ({g.tank_length})")
            _check_contains_water(g.tank_height, g.column_height, "column_height")
            _resolved(g.column_width, dx, "geometry.column_width")
            _resolved(g.column_height, dx, "geometry.column_height")
        elif isinstance(g, ChannelGeometry):
            _resolved(2 * g.half_width, dx, "geometry.half_width (x2)")
            for key in ("length", "depth") if self.case.dim == 3 else ("length",):
                if getattr(g, key) is not None:
                    check_whole_spacings(key, getattr(g, key), dx)
        if self.case.dim == 3 and hasattr(g, "tank_depth"):
            _resolved(g.tank_depth, dx, "geometry.tank_depth")
        check_sound_speed(self)
        n = estimated_particle_count(self)
        if n > MAX_PARTICLES:
            raise ValueError(f"sph.dx = {dx} gives about {n:.3g} particles, above the limit of "
                             f"{MAX_PARTICLES:.0e}: use a larger sph.dx")
        return self

    # ---- derived quantities -------------------------------------------------------------
    @property
    def has_fluid(self) -> bool:
        return self.geometry.kind not in DEM_KINDS

    @property
    def has_grains(self) -> bool:
        return self.geometry.kind in DEM_KINDS or self.is_coupled

    @property
    def is_coupled(self) -> bool:
        return self.geometry.kind in COUPLED_KINDS

    @property
    def smoothing_length(self) -> float:
        return self.sph.h_factor * self.sph.dx

    def gravity_vector(self):
        return (self.gravity.x, self.gravity.y, self.gravity.z)


def expected_max_speed(case: Case) -> float:
    """The speed scale a case is expected to reach: free fall from the highest water column,
    sqrt(2 g H), or the analytic centreline speed of a channel, F d^2 / (2 nu)."""
    g = case.geometry
    gravity = abs(case.gravity.z) or 9.81
    if isinstance(g, TankGeometry):
        return math.sqrt(2 * gravity * g.water_height)
    if isinstance(g, DamBreakGeometry):
        return math.sqrt(2 * gravity * g.column_height)
    if isinstance(g, SeepageGeometry):
        gravity = seepage_acceleration(case)
    if isinstance(g, COUPLED_GEOMETRIES):
        return math.sqrt(2 * gravity * water_column(g))
    nu = case.fluid.viscosity / case.fluid.rest_density
    return g.body_force * g.half_width**2 / (2 * nu) if nu > 0 else math.inf


def check_sound_speed(case: Case) -> None:
    """Weak compressibility needs c0 >= 10 u_max (density error ~ (u/c0)^2 <= 1%, paper Eq. 18
    text); a smaller given c0 is refused with the value that would do."""
    c0 = case.fluid.sound_speed
    if c0 is None:
        return
    u = expected_max_speed(case)
    if c0 < MACH_FACTOR * u:
        raise ValueError(f"fluid.sound_speed = {c0:g} m/s is below {MACH_FACTOR:g} x the expected "
                         f"maximum speed {u:.3g} m/s: set it to at least {MACH_FACTOR * u:.3g} "
                         "m/s, or leave it out for the default")


def _check_contains_water(tank_height, water_height, water_key: str) -> None:
    if tank_height is not None and tank_height < water_height:
        raise ValueError(f"geometry.tank_height ({tank_height}) is below geometry.{water_key} "
                         f"({water_height}): the tank does not contain its water; raise "
                         "tank_height")


def _resolved(length: float, dx: float, key: str, minimum: int = 4) -> None:
    if length / dx < minimum:
        raise ValueError(f"{key} = {length} spans only {length / dx:.2g} particles of "
                         f"sph.dx = {dx}; it needs at least {minimum}: reduce sph.dx")


def estimated_particle_count(case: Case) -> float:
    g = case.geometry
    dx = case.sph.dx
    depth = 1.0
    if isinstance(g, TankGeometry):
        area = (g.tank_width + 6 * dx) * ((g.tank_height or 1.2 * g.water_height) + 3 * dx)
        if case.case.dim == 3:
            depth = g.tank_depth + 6 * dx
    elif isinstance(g, DamBreakGeometry):
        area = (g.tank_length + 6 * dx) * ((g.tank_height or 1.2 * g.column_height) + 3 * dx)
        if case.case.dim == 3:
            depth = g.tank_depth + 6 * dx
    elif isinstance(g, COUPLED_GEOMETRIES):
        length, height, extent_y = coupled_extent(g, case.case.dim)
        area = (length + 6 * dx) * (height + 6 * dx)
        if case.case.dim == 3:
            depth = extent_y + 6 * dx
    else:
        area = (g.length or 16 * dx) * (2 * g.half_width + 6 * dx)
        if case.case.dim == 3:
            depth = g.depth or 16 * dx
    if dx**3 == 0.0:  # underflows: the count is beyond any limit
        return float("inf")
    count = area / dx**2
    if case.case.dim == 3:
        count *= depth / dx
    return count if math.isfinite(count) else float("inf")


# ---- loading ------------------------------------------------------------------------------
def format_validation_error(err: ValidationError) -> str:
    lines = []
    for e in err.errors():
        loc = list(e["loc"])
        full_loc = tuple(loc)
        if len(loc) > 2 and loc[0] == "geometry":
            loc.pop(1)  # the union's tag (the geometry kind) is not a key the user wrote
        key = ".".join(str(p) for p in loc)
        msg = e["msg"].removeprefix("Value error, ")
        if e["type"] == "extra_forbidden":
            msg = "unknown key"
            close = did_you_mean(Case, full_loc)
            if close:
                prefix = "".join(f"{p}." for p in loc[:-1])
                msg += " (did you mean " + " or ".join(f"'{prefix}{c}'" for c in close) + "?)"
            section = f" {full_loc[0]}" if len(full_loc) > 1 else ""
            msg += f"; `sphdem keys{section}` lists the keys"
        elif e["type"] == "missing":
            msg = "required key is missing"
        elif e["type"] == "model_type":
            msg = "must be a table of keys (a [section] in TOML)"
        value = e.get("input")
        shown = "" if isinstance(value, dict) or value is None else f" (got {value!r})"
        lines.append(f"  {key or '<case>'}: {msg}{shown}")
    return "invalid case:\n" + "\n".join(lines)


def case_from_dict(data: dict) -> Case:
    if not isinstance(data, dict):
        raise CaseError("invalid case: the top level must be a table of sections")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            return Case.model_validate(data)
    except ValidationError as err:
        raise CaseError(format_validation_error(err)) from None


BUILTIN = resources.files("sphdem.case") / "builtin"


def builtin_case_names() -> list[str]:
    return sorted(p.name[:-5] for p in BUILTIN.iterdir() if p.name.endswith(".toml"))


def builtin_case_path(name: str):
    return BUILTIN / f"{name}.toml"


def read_toml(source) -> dict:
    try:
        if isinstance(source, (str, Path)) and not str(source).endswith(".toml"):
            if str(source) in builtin_case_names():
                return tomllib.loads(builtin_case_path(str(source)).read_text())
            raise CaseError(f"unknown case '{source}': give a built-in name "
                            f"({', '.join(builtin_case_names())}) or a .toml file")
        path = Path(source)
        if not path.exists():
            raise CaseError(f"case file '{path}' does not exist")
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise CaseError(f"case file '{source}' is not valid TOML: {err}") from None


def parse_value(text: str):
    """A --set value: TOML scalar syntax (numbers, true/false, "strings", [arrays]); a bare word is
    taken as a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    for item in overrides or []:
        if "=" not in item:
            raise CaseError(f"--set '{item}': expected key=value, e.g. sph.dx=0.01")
        key, text = item.split("=", 1)
        parts = key.strip().split(".")
        if not all(parts):
            raise CaseError(f"--set '{item}': the key '{key}' is malformed")
        node = data
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise CaseError(f"--set '{item}': '{p}' is a value, not a section")
        node[parts[-1]] = parse_value(text.strip())
    return data


def deep_merge(base: dict, top: dict) -> dict:
    """base with top's values laid over it, table by table."""
    out = dict(base)
    for key, value in top.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = value
    return out


def apply_preset(data: dict, overrides: list[str]) -> dict:
    """The case file's values, then those of the preset named by case.preset (from the file's
    [presets] table, or from --set case.preset=NAME), then the overrides. A resolved case.toml
    has no [presets] table: its values are already the preset's."""
    presets = data.pop("presets", None)
    chosen = apply_overrides(copy.deepcopy(data), overrides).get("case", {})
    name = chosen.get("preset") if isinstance(chosen, dict) else None
    if presets is not None and (not isinstance(presets, dict)
                                or not all(isinstance(v, dict) for v in presets.values())):
        raise CaseError("presets.NAME: each preset must be a table [presets.NAME] of case "
                        "values")
    if presets is None or name is None:
        return apply_overrides(data, overrides)
    if not isinstance(name, str):
        raise CaseError(f"case.preset = {name!r}: expected the name of a preset, one of "
                        f"{', '.join(sorted(presets))}")
    if name not in presets:
        raise CaseError(f"case.preset = {name!r} is not a preset of this case: use one of "
                        f"{', '.join(sorted(presets))}")
    return apply_overrides(deep_merge(data, presets[name]), overrides)


def load_case(source, overrides: list[str] | None = None) -> Case:
    """Read a built-in name or a TOML file, apply its preset and the `key=value` overrides, and
    validate."""
    data = copy.deepcopy(source) if isinstance(source, dict) else read_toml(source)
    return case_from_dict(apply_preset(data, overrides or []))

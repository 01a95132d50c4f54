"""The case sections of the fluid-grain coupling (docs/paper_model.md 4) and the geometries of the coupled
verification cases. SI units."""
from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field, field_validator

from .flume_schema import FLUME_GEOMETRIES, check_flume
from .schema_base import LOOPS, NonNegative, Positive, Section

#: the unresolved coupling needs the fluid's support to hold several grains: h >= 2 d50
MIN_H_OVER_D50 = 2.0
#: a periodic length may differ from a whole number of sph.dx by this fraction of it (round-off)
PERIODIC_SPACING_TOLERANCE = 1e-6


class CouplingSection(Section):
    @field_validator("drag", mode="before")
    @classmethod
    def _drag_was_a_switch(cls, value):
        """Case files and checkpoints before the drag closures wrote `drag = true/false`."""
        if value is True:
            return "gidaspow"
        if value is False:
            return "none"
        return value

    model: Literal["paper", "averaged"] = Field(
        "paper", description="'paper': the water does not see the grains' volume and the "
                             "resting bed is a boundary (docs/paper_model.md 4); 'averaged': "
                             "the water carries its volume fraction, fills the pores and "
                             "exchanges drag and pressure-gradient force with every grain "
                             "(docs/model.md)")
    bed_water: Literal["saturated", "dry"] = Field(
        "saturated", description="with model = 'averaged': a bed's pores start full of water "
                                 "at rest up to the bed's top ('saturated', as in scour "
                                 "experiments) or empty ('dry')")
    slab_thickness: Positive | None = Field(
        None, description="2D: the slab a grain monolayer fills, t [m]; default d50 (docs/paper_model.md 3)")
    drag: Literal["gidaspow", "di-felice", "beetstra", "none"] = Field(
        "gidaspow", description="drag closure: 'gidaspow' (Ergun / Wen-Yu, the paper's Eqs. "
                                "28-32), 'di-felice' (Di Felice 1994), 'beetstra' (Beetstra et "
                                "al. 2007), or 'none' (docs/model.md)")
    drag_viscosity: Literal["auto", "mixture", "suspension", "water"] = Field(
        "auto", description="the viscosity in the drag and its Reynolds number: 'mixture' "
                            "(the fluid's mu_mix, Eqs. 15-16 and 31, the Bingham yield part "
                            "included), 'suspension' (Eq. 16 on mu0: no yield part; the same "
                            "as 'mixture' for a Newtonian fluid), 'water' (fluid.viscosity), "
                            "'auto': 'suspension' for model = 'paper', 'water' for "
                            "'averaged' (docs/model.md)")
    buoyancy: bool = Field(True, description="-V grad P, Eq. 33", json_schema_extra=LOOPS)
    buoyancy_gradient: Literal["auto", "fit", "water"] = Field(
        "auto", description="grad P for Eq. 33: 'fit', a linear least-squares fit of P (exact "
                            "for a linear field, also where a bed or the surface cuts the "
                            "support); 'water', the water's own pressure acceleration at the "
                            "grain (exact for water at rest, noisy where the support is cut); "
                            "'auto', the water's where it fills the support, the fit where the "
                            "support is cut (docs/model.md)")
    viscous_term: bool = Field(False, description="V mu_mix lap(u), Eq. 34 (Morris Laplacian)",
                               json_schema_extra=LOOPS)
    bed_boundary: bool = Field(
        True, description="resting bed grains are a fixed boundary for the fluid (docs/paper_model.md 4.5)")
    bed_rest_rule: Literal["no-sliding", "slow"] = Field(
        "no-sliding", description="which grains make the bed surface the fluid stands on: "
                                  "'no-sliding' (in contact, none on the Coulomb limit: the "
                                  "complement of docs/paper_model.md 4.4's mobilised grains) or 'slow' (in "
                                  "contact and slower than bed_rest_speed; docs/model.md)")
    bed_rest_speed: Positive = Field(
        0.02, description="with bed_rest_rule = 'slow': grains slower than this [m/s] rest")
    mobilisation: Literal["sliding", "moving"] = Field(
        "moving", description="which exposed grains count as suspended in alpha_s (Eq. 17): "
                              "'sliding' (no contact, or one on the Coulomb limit: the paper's "
                              "words, docs/paper_model.md 4.4; a fifth of a resting bed flickers "
                              "on that limit) or 'moving' (no contact, or one on the limit and "
                              "faster than mobilised_speed; docs/model.md)")
    mobilised_speed: Positive = Field(
        0.02, description="with mobilisation = 'moving': a grain in contact counts as carried "
                          "only above this speed [m/s]")
    bed_hold_time: NonNegative = Field(
        0.0, description="a column of the bed surface descends only once its resting grains "
                         "have stood lower for this long [s]; rising is immediate (0: at once)")
    bed_shelter: bool = Field(
        True, description="the bed's boundary particles count as water at rest in the fluid "
                          "velocity at a grain (u_bar): grains inside the bed are sheltered from "
                          "the flow above it (docs/model.md); false: Eq. 30 over the water only",
        json_schema_extra=LOOPS)
    porosity_floor: Annotated[float, Field(gt=0, lt=1, allow_inf_nan=False)] = Field(
        0.2, description="the local porosity is kept at least this (a kernel sum can overshoot "
                         "in dense packings; random close packing leaves 0.36)",
        json_schema_extra=LOOPS)
    porosity_refresh: Annotated[float, Field(gt=0, allow_inf_nan=False)] = Field(
        0.25, description="the grain sums of the porosity are taken again once a grain may have "
                          "moved this many d50 (and at every list rebuild)")
    displaced_weight: bool = Field(
        True, description="the water a grain in the water displaces is taken off the water's "
                          "weight (the fluid gets -(F_k + rho0 V_k g) back, docs/model.md); "
                          "false: -F_k, so the water also carries the grains' volume of water",
        json_schema_extra=LOOPS)
    porosity_sum: Literal["pairs", "lattice"] = Field(
        "pairs", description="how the grain sums of the porosity are taken: 'pairs' (over every "
                             "grain within 2h) or 'lattice' (grain volumes spread on a lattice "
                             "and smoothed with the kernel; far cheaper when h is many d50: "
                             "docs/model.md)")
    porosity_lattice_cells: Annotated[int, Field(ge=2, le=32)] = Field(
        8, description="with porosity_sum = 'lattice': lattice nodes per smoothing length h")
    drag_step_factor: Annotated[float, Field(gt=0, le=1, allow_inf_nan=False)] = Field(
        0.5, description="the fluid step is at most this x the shortest drag relaxation time "
                         "rho / zeta, since the drag is held fixed through a step")

    def slab(self, diameter: float) -> float:
        """The 2D slab t a grain monolayer fills: slab_thickness, default d50 (`diameter`)."""
        return self.slab_thickness or diameter


class SettlingGrainGeometry(Section):
    """One grain released at rest in a tank of still water."""

    kind: Literal["settling-grain"] = "settling-grain"
    tank_width: Positive = Field(0.04, description="[m]")
    tank_depth: Positive = Field(0.04, description="extent along y (3D only) [m]")
    water_height: Positive = Field(0.08, description="[m]")
    tank_height: Positive | None = Field(None, description="default: 1.2 x water_height")
    release_height: Positive = Field(0.07, description="height of the grain's centre [m]")


class HinderedSettlingGeometry(Section):
    """A uniform suspension at grain volume fraction phi in a closed box of water, periodic along
    x (and y in 3D): the grains settle against the fluid's return flow."""

    kind: Literal["hindered-settling"] = "hindered-settling"
    box_width: Positive = Field(0.02, description="periodic length along x [m]")
    box_depth: Positive = Field(0.02, description="periodic extent along y (3D only) [m]")
    box_height: Positive = Field(0.04, description="floor to lid [m]")
    volume_fraction: Annotated[float, Field(gt=0, le=0.4, allow_inf_nan=False)] = Field(
        0.05, description="phi, grain volume per volume of the slab (2D) or box (3D)")
    suspension_height: Annotated[float, Field(gt=0, le=1, allow_inf_nan=False)] = Field(
        0.75, description="the grains fill the box up to this share of its height")
    walls: bool = Field(True, description="a floor and a lid; false: periodic along z too, no "
                                          "wall anywhere (for conservation checks)")


class StillWaterBedGeometry(Section):
    """A settled bed on the floor of a tank, under still water."""

    kind: Literal["still-water-bed"] = "still-water-bed"
    tank_width: Positive = Field(0.06, description="the bed spans the tank [m]")
    tank_depth: Positive = Field(0.01, description="extent along y (3D only) [m]")
    bed_height: Positive = Field(0.015, description="[m]")
    water_depth: Positive = Field(0.05, description="water above the bed [m]")
    water_length: Positive | None = Field(
        None, description="water only over x < this, released at t = 0 to run over the bed "
                          "(a dam break on a bed); default: the whole tank (still water)")


class SeepageGeometry(Section):
    """A falling-head permeameter: a column of water over a sand layer that rests on a
    permeable floor at z = 0 (the grains' floor, which the water passes), periodic along x (and
    y in 3D); the water drains through the layer and falls out of the domain below it. Needs
    coupling.model = "averaged"."""

    kind: Literal["seepage"] = "seepage"
    column_width: Positive = Field(0.01, description="periodic length along x [m]")
    column_depth: Positive = Field(0.01, description="periodic extent along y (3D only) [m]")
    bed_height: Positive = Field(0.012, description="the sand layer's thickness L [m]")
    water_height: Positive = Field(0.012, description="the water column above the layer at "
                                                      "t = 0, h0 [m]")
    drop: Positive = Field(0.004, description="open fall under the floor before the outflow "
                                              "face [m]")
    body_force: float = Field(
        0.0, description="a downward acceleration on the water alone, added to gravity's (the "
                         "grains and their deposition keep gravity): the drive through the "
                         "layer becomes rho0 (|g_z| + b) z_s / L, for faster seepage, or "
                         "slower with b < 0 (|g_z| + b must stay positive) [m/s^2]")
    bed_grains: Literal["fixed", "free"] = Field(
        "fixed", description="'fixed': the layer's grains are held (the permeability is the "
                             "deposited packing's); 'free': they rest on the floor under the "
                             "seepage force")


def seepage_acceleration(case) -> float:
    """The downward acceleration on the permeameter's water: |g_z| plus geometry.body_force."""
    return abs(case.gravity.z) + case.geometry.body_force


COUPLED_GEOMETRIES = (SettlingGrainGeometry, HinderedSettlingGeometry, StillWaterBedGeometry,
                      SeepageGeometry, *FLUME_GEOMETRIES)
COUPLED_KINDS = tuple(g.model_fields["kind"].default for g in COUPLED_GEOMETRIES)


def check_periodic_extents(case, periodic) -> None:
    """Each periodic (key, length) of the geometry spans at least 3 interaction radii
    2h (1 + sph.skin) of the neighbour search and a whole number of sph.dx, or the error names
    the key."""
    reach = 2.0 * case.smoothing_length * (1.0 + case.sph.skin)
    for key, length in periodic:
        if length < 3.0 * reach:
            raise ValueError(f"geometry.{key} = {length} is periodic and must span at least "
                             f"3 interaction radii 2h(1 + sph.skin) = {3 * reach:.3g} m: "
                             "enlarge it or reduce sph.dx")
        check_whole_spacings(key, length, case.sph.dx)


def check_whole_spacings(key, length, dx) -> None:
    """A periodic length holds a whole number of water spacings: the lattice (case/lattice.py,
    round(L / dx) points) otherwise meets its own image across the seam closer or further than
    dx, and the water starts squeezed or stretched by up to dx / (2 L) on average, with a seam
    of tension or compression (the fixed packed bed of docs/validation.md read -4.2% against
    Ergun in a 20 mm box at dx = 0.9 mm, +0.2% in 19.8 mm)."""
    spacings = length / dx
    whole = round(spacings)
    if abs(spacings - whole) > PERIODIC_SPACING_TOLERANCE * max(whole, 1):
        fits = [n * dx for n in (math.floor(spacings), math.ceil(spacings)) if n > 0]
        raise ValueError(f"geometry.{key} = {length} is periodic and holds {spacings:.4g} "
                         f"water spacings sph.dx = {dx}: the lattice would meet itself across "
                         f"the seam {100 * abs(whole - spacings) / spacings:.2g}% off; use "
                         f"geometry.{key} = {' or '.join(f'{f:.6g}' for f in fits)} m, or "
                         f"sph.dx = {length / max(whole, 1):.6g} m")


def check_coupling(case) -> None:
    """Choices the coupling cannot run with, with the key to change."""
    h = case.smoothing_length
    d50 = case.grains.diameter
    if h < MIN_H_OVER_D50 * d50:
        raise ValueError(
            f"sph.dx = {case.sph.dx:g} m gives h = {h:.3g} m, below {MIN_H_OVER_D50:g} x d50 = "
            f"{MIN_H_OVER_D50 * d50:.3g} m: the unresolved coupling needs several grains in the "
            f"fluid's support; use sph.dx >= {MIN_H_OVER_D50 * d50 / case.sph.h_factor:.3g} m "
            "or smaller grains")
    g = case.geometry
    check_flume(case)
    if isinstance(g, SettlingGrainGeometry):
        r = 0.5 * case.grains.largest_diameter
        if not (r < g.release_height < g.water_height - r):
            raise ValueError(f"geometry.release_height = {g.release_height} must put the grain "
                             f"inside the water (between {r:.3g} and "
                             f"{g.water_height - r:.3g} m)")
        if g.tank_height is not None and g.tank_height < g.water_height:
            raise ValueError(f"geometry.tank_height ({g.tank_height}) is below "
                             f"geometry.water_height ({g.water_height}): raise tank_height")
    if isinstance(g, HinderedSettlingGeometry):
        periodic = [("box_width", g.box_width)]
        if case.case.dim == 3:
            periodic.append(("box_depth", g.box_depth))
        if not g.walls:
            periodic.append(("box_height", g.box_height))
        check_periodic_extents(case, periodic)
    if isinstance(g, StillWaterBedGeometry) and g.water_length is not None \
            and g.water_length > g.tank_width:
        raise ValueError(f"geometry.water_length ({g.water_length}) exceeds geometry.tank_width "
                         f"({g.tank_width}): the water must fit in the tank")
    if isinstance(g, SeepageGeometry):
        if case.coupling.model != "averaged" or case.coupling.bed_water != "saturated":
            raise ValueError("geometry.kind = 'seepage' drains water through a sand layer: it "
                             "needs coupling.model = 'averaged' and coupling.bed_water = "
                             "'saturated' (the paper's water cannot enter a bed)")
        periodic = [("column_width", g.column_width)]
        if case.case.dim == 3:
            periodic.append(("column_depth", g.column_depth))
        check_periodic_extents(case, periodic)
        if seepage_acceleration(case) <= 0.0:
            raise ValueError(f"geometry.body_force = {g.body_force} cancels gravity's "
                             f"{abs(case.gravity.z):g} m/s^2: the water would not drain; keep "
                             f"it above {-abs(case.gravity.z):g}")
        if g.bed_height < 2.0 * h:
            raise ValueError(f"geometry.bed_height = {g.bed_height} is thinner than the "
                             f"fluid's support 2h = {2 * h:.3g} m: raise it or reduce sph.dx")
    if isinstance(g, (StillWaterBedGeometry, SeepageGeometry)) \
            and g.bed_height < 3 * case.grains.largest_diameter:
        raise ValueError(f"geometry.bed_height = {g.bed_height} holds fewer than 3 grains of "
                         f"grains.diameter = {case.grains.diameter}: raise it")


def coupled_extent(g, dim: int):
    """(length, height, depth) of a coupled case's fluid region, for the size estimates."""
    if isinstance(g, FLUME_GEOMETRIES):
        return g.extent()
    if isinstance(g, SettlingGrainGeometry):
        return g.tank_width, g.tank_height or 1.2 * g.water_height, g.tank_depth
    if isinstance(g, HinderedSettlingGeometry):
        return g.box_width, g.box_height, g.box_depth
    if isinstance(g, SeepageGeometry):
        return g.column_width, g.drop + (g.bed_height + g.water_height) * 1.2, g.column_depth
    return g.tank_width, g.bed_height + 1.2 * g.water_depth, g.tank_depth


def water_column(g) -> float:
    """The highest water column (for c0 and the expected speed)."""
    if isinstance(g, FLUME_GEOMETRIES):
        return g.water_column
    if isinstance(g, SettlingGrainGeometry):
        return g.water_height
    if isinstance(g, HinderedSettlingGeometry):
        return g.box_height
    if isinstance(g, SeepageGeometry):
        return g.bed_height + g.water_height
    return g.water_depth


def coupled_grain_estimate(g, diameter: float, dim: int) -> float:
    """About how many grains a coupled case holds."""
    if isinstance(g, SettlingGrainGeometry):
        return 1.0
    if isinstance(g, FLUME_GEOMETRIES):
        count = g.grain_area() / diameter**2
        return count * g.tank_depth / diameter if dim == 3 else count
    length, height, depth = coupled_extent(g, dim)
    if isinstance(g, (StillWaterBedGeometry, SeepageGeometry)):
        height = g.bed_height
    count = length * height / diameter**2
    if dim == 3:
        count *= depth / diameter
    if isinstance(g, HinderedSettlingGeometry):
        count *= g.volume_fraction
    return count

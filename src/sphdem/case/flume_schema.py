"""The flume of the paper's experiments (docs/paper_model.md 6; Khanpour et al. 2016): a reservoir behind a
gate at x = reservoir_length, with the downstream floor at the reservoir floor's level (z = 0)
and an open end where the water leaves (counted as outflow) and a sediment trap (a wall for the
grains only) keeps the sand. SI units. docs/cases.md gives every dimension the paper leaves
open."""
from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, field_validator

from .schema_base import NonNegative, Positive, Section


class InflowSection(Section):
    """Sediment-laden inflow (paper Sec. 4): a thin grain layer on the reservoir floor behind the
    gate, collapsing into the jet when the gate opens."""

    alpha_s0: Annotated[float, Field(ge=0, le=0.05, allow_inf_nan=False)] = Field(
        0.0, description="initial sediment volume fraction of the reservoir water (0: clear "
                         "water; 0.001 is about a third of a layer of 0.85 mm grains)")
    diameter: Positive | None = Field(
        None, description="diameter of the inflow's grains [m], all one size (the paper's Sec. 4: "
                          "1.8e-4); default grains.diameter with grains.diameter_spread. Finer "
                          "than the bed, they take sub-steps of their own "
                          "(dem.substepping = 'by-size')")


class ScourSection(Section):
    """How the wall jet's scour hole is read off the grains' bed profile (docs/model.md 6)."""

    bed_smoothing_bins: Annotated[int, Field(ge=1, le=99)] = Field(
        5, description="the depth below the initial bed is a running median over this many "
                       "profile bins (each 2 largest diameters wide) before D, L and x are "
                       "read; odd; 1 reads the raw profile, whose single-bin gaps read as "
                       "spikes")
    across: Literal["centreline", "mean"] = Field(
        "centreline", description="3D only: the bed profile (and D, L, x) of the profile bins "
                                  "on the flume's centreline ('centreline': the middle one or "
                                  "two of the bins 2 largest diameters wide across it), or the "
                                  "mean over its width ('mean')")

    @field_validator("bed_smoothing_bins")
    @classmethod
    def _odd(cls, value: int) -> int:
        if value % 2 == 0:
            raise ValueError(f"must be odd so the window is centred on its bin (got {value}): "
                             f"use {value - 1} or {value + 1}")
        return value


class WallJetGeometry(Section):
    """Test 1: water behind a gate that lifts by gate_lift_height; the wall jet under it scours a
    sand bed filling a pit downstream, its top flush with the floor."""

    kind: Literal["wall-jet"] = "wall-jet"
    reservoir_length: Positive = Field(0.7, description="back wall to gate [m] (paper: 0.7)")
    water_depth: Positive = Field(0.15, description="water behind the gate [m] (paper: 0.15)")
    flume_height: Positive = Field(0.2, description="height of the walls and gate [m] (0.2)")
    gate_lift_height: Positive = Field(0.05, description="the gate rises by this much [m]")
    gate_lift_duration: Positive = Field(0.05, description="... over this time [s]")
    apron_length: NonNegative = Field(
        0.0, description="rigid floor between the gate and the sand [m] (not given: 0)")
    bed_length: Positive = Field(0.45, description="sand bed length [m] (paper: 0.45)")
    bed_height: Positive = Field(0.085, description="sand bed depth [m] (paper: 0.085)")
    tail_length: Positive = Field(
        0.05, description="rigid floor after the bed, up to the open end [m] (not given)")
    tank_depth: Positive = Field(0.02, description="extent along y (3D only) [m]")

    @property
    def bed_start(self) -> float:
        """x of the sand's upstream edge: the gate's downstream face plus the apron. The gate's
        own thickness is added by the builder (it depends on sph.dx)."""
        return self.reservoir_length + self.apron_length

    def extent(self):
        """(length, height, depth) of the fluid region, for the size estimates."""
        length = self.reservoir_length + self.apron_length + self.bed_length + self.tail_length
        return length, self.flume_height + self.bed_height, self.tank_depth

    @property
    def water_column(self) -> float:
        return self.water_depth

    def grain_area(self) -> float:
        return self.bed_length * self.bed_height


class ReservoirFlushingGeometry(Section):
    """Test 2: a dense sand layer on the reservoir floor with water over it; the gate at
    x = reservoir_length is removed at t = 0 and both run out over the downstream floor."""

    kind: Literal["reservoir-flushing"] = "reservoir-flushing"
    reservoir_length: Positive = Field(1.0, description="back wall to gate [m] (paper: 1 m)")
    sediment_height: Positive = Field(
        0.05, description="sand layer thickness: its top stands this far above the downstream "
                          "floor [m] (paper: 0.05)")
    water_depth: Positive = Field(0.15, description="water over the sand [m] (paper: 0.15)")
    flume_height: Positive = Field(0.3, description="height of the walls [m] (not given)")
    downstream_length: Positive = Field(
        0.5, description="rigid floor from the gate to the open end [m] (not given)")
    gauge_offset: NonNegative = Field(
        0.0, description="the gate gauges sit this far downstream of the gate [m]")
    tank_depth: Positive = Field(0.02, description="extent along y (3D only) [m]")

    def extent(self):
        return (self.reservoir_length + self.downstream_length, self.flume_height,
                self.tank_depth)

    @property
    def water_column(self) -> float:
        return self.sediment_height + self.water_depth

    def grain_area(self) -> float:
        return self.reservoir_length * self.sediment_height


FLUME_GEOMETRIES = (WallJetGeometry, ReservoirFlushingGeometry)


def check_flume(case) -> None:
    """Flume dimensions that cannot be built, with the key to change."""
    g = case.geometry
    d = case.grains.largest_diameter
    if isinstance(g, WallJetGeometry):
        if g.water_depth >= g.flume_height:
            raise ValueError(f"geometry.water_depth ({g.water_depth}) must be below "
                             f"geometry.flume_height ({g.flume_height}): raise flume_height")
        if g.gate_lift_height >= g.water_depth:
            raise ValueError(f"geometry.gate_lift_height ({g.gate_lift_height}) must be below "
                             f"geometry.water_depth ({g.water_depth})")
        if g.bed_height < 3 * d or g.bed_length < 3 * d:
            raise ValueError(f"geometry.bed_length x bed_height = {g.bed_length} x "
                             f"{g.bed_height} m holds fewer than 3 grains of grains.diameter "
                             f"= {case.grains.diameter} across: enlarge it")
        if case.inflow.alpha_s0 > 0 and g.gate_lift_height < 3 * d:
            raise ValueError(f"geometry.gate_lift_height ({g.gate_lift_height}) leaves no room "
                             "for the inflow grains under the gate: raise it")
    if isinstance(g, ReservoirFlushingGeometry):
        if g.sediment_height + g.water_depth >= g.flume_height:
            raise ValueError(f"geometry.sediment_height + water_depth = "
                             f"{g.sediment_height + g.water_depth} must be below "
                             f"geometry.flume_height ({g.flume_height}): raise flume_height")
        if g.sediment_height < 3 * d:
            raise ValueError(f"geometry.sediment_height = {g.sediment_height} holds fewer than "
                             f"3 grains of grains.diameter = {case.grains.diameter}: raise it")
        if g.gauge_offset >= g.downstream_length:
            raise ValueError(f"geometry.gauge_offset ({g.gauge_offset}) must lie on the "
                             f"downstream floor (< downstream_length = {g.downstream_length})")
        if case.inflow.alpha_s0 > 0:
            raise ValueError("inflow.alpha_s0 is for the wall-jet case; the reservoir of "
                             "reservoir-flushing holds its own sand layer: leave it at 0")

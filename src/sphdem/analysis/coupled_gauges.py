"""Gauges of the coupled cases written to series.csv: the coupling's own diagnostics (steps,
mobilised grains, alpha_s) and each coupled case's gauges."""
import numpy as np

from ..case.coupled_schema import seepage_acceleration
from ..state import FLUID, FREE_GRAIN
from .flume_gauges import FlumeGauges
from .gauges import probe_pressure

FLUME_KINDS = ("wall-jet", "reservoir-flushing")

COUPLING_DIAGNOSTIC_NAMES = ["dt_fluid", "dt_grain", "grain_substeps", "mobilised_grains",
                             "exposed_grains", "max_sediment_fraction", "fluid_wall_corrections",
                             "bounded_viscosity_count", "artificial_to_laminar_near_grains"]


def coupling_diagnostics(sim) -> dict:
    c = sim.coupling
    p = sim.particles
    fluid = p.kind == FLUID
    bound = sim.rheology_params.max_viscosity
    return {"dt_fluid": sim.last_dt, "dt_grain": sim.grains.dt, "grain_substeps": c.substeps,
            "mobilised_grains": int(c.mobilised.sum()), "exposed_grains": int(c.exposed.sum()),
            "max_sediment_fraction": float(p.sediment_fraction[fluid].max(initial=0.0)),
            "fluid_wall_corrections": sim.fluid_wall_corrections,
            "bounded_viscosity_count": int(np.count_nonzero(p.viscosity[fluid] >= bound))
            if bound > 0 else 0,
            "artificial_to_laminar_near_grains": artificial_to_laminar_near_grains(sim)}


def fluid_near_grains(sim) -> np.ndarray:
    """The fluid particles with a grain within the coupling's reach (its grain->fluid rows)."""
    c = sim.coupling
    p = sim.particles
    table, counts = c.table.table, c.table.counts
    filled = np.arange(table.shape[1])[None, :] < counts[:, None]
    near = np.zeros(len(p), dtype=bool)
    near[table[filled]] = True
    return near & (p.kind == FLUID)


def artificial_to_laminar_near_grains(sim) -> float:
    """sum |dv/dt| of the artificial viscosity over sum |dv/dt| of the laminar viscous term
    (Morris or stress, with mu_mix), over the fluid particles near the grains: how much of the
    viscous stress the bed sees is numerical (issue 19). 0 without artificial viscosity; NaN
    without laminar viscosity, fluid near the grains or a neighbour list (before the first
    step)."""
    if sim.sph_params.artificial_alpha == 0.0:
        return 0.0
    p = sim.particles
    pairs = sim.nbr.pairs()
    if len(pairs.counts) != len(p):  # no rates evaluation yet (the output at t = 0)
        return float("nan")
    near = np.flatnonzero(fluid_near_grains(sim))
    artificial = np.zeros(len(p))
    laminar = np.zeros(len(p))
    sim.backend.viscous_parts(p.arrays(), pairs, sim.box, sim.sph_params, near, artificial,
                              laminar)
    total = laminar[near].sum()
    return float(artificial[near].sum() / total) if total > 0 else float("nan")


class CoupledGauges:
    """Each coupled case's own gauges; the grains' start positions are kept for displacements."""

    def __init__(self, sim):
        self.kind = sim.case.geometry.kind
        self.flume = FlumeGauges(sim) if self.kind in FLUME_KINDS else None
        g = sim.grains.grains
        self.start = {int(pid): pos.copy() for pid, pos in zip(g.pid, g.pos)}

    def names(self) -> list:
        if self.flume is not None:
            return self.flume.names()
        return COUPLED_CASE_GAUGES.get(self.kind, [])

    def values(self, sim) -> dict:
        if self.flume is not None:
            return self.flume.values(sim)
        c = sim.coupling
        g = sim.grains.grains
        free = g.kind == FREE_GRAIN
        if self.kind == "settling-grain":
            return {"grain_z": float(g.pos[0, 2]), "grain_vz": float(g.vel[0, 2]),
                    "grain_slip_vz": float(g.vel[0, 2] - c.per_grain("u_bar")[0, 2]),
                    "grain_porosity": float(c.porosity[0])}
        if self.kind == "hindered-settling":
            u_bar = c.per_grain("u_bar")
            return {"mean_grain_vz": float(g.vel[free, 2].mean()),
                    "mean_fluid_vz_at_grains": float(u_bar[free, 2].mean()),
                    "mean_slip_vz": float((g.vel[free, 2] - u_bar[free, 2]).mean()),
                    "mean_porosity": float(c.porosity[free].mean())}
        if self.kind == "still-water-bed":
            p = sim.particles
            fluid = p.kind == FLUID
            speed = np.sqrt(np.einsum("ij,ij->i", p.vel[fluid], p.vel[fluid]))
            start = np.array([self.start[int(pid)] for pid in g.pid])
            moved = np.sqrt(((g.pos - start) ** 2).sum(axis=1))
            bed_top = sim.case.geometry.bed_height
            return {"u_max": float(speed.max(initial=0.0)),
                    "grain_disp_max": float(moved[free].max(initial=0.0)),
                    "grains_moved": int((moved[free] > sim.case.grains.diameter).sum()),
                    "p_bed": probe_pressure(sim, sim.scene.probes["p_bed"]),
                    "fluid_depth_into_bed": float(bed_top - p.pos[fluid, 2].min()),
                    "front_x": float(p.pos[fluid, 0].max() + 0.5 * sim.case.sph.dx)}
        if self.kind == "seepage":
            return seepage_gauges(sim)
        return {}


def seepage_gauges(sim) -> dict:
    """The permeameter: the head above the floor z_s (the highest water particle plus dx/2),
    the downward superficial velocity U in the layer (its water's momentum over rho0 A L), the
    head's decay rate U / z_s (= -d ln z_s / dt while the water above the layer is clear) and
    the layer's Darcy permeability k = mu U L / (rho0 g z_s)."""
    case = sim.case
    g = case.geometry
    p = sim.particles
    fluid = p.kind == FLUID
    layer = fluid & (p.pos[:, 2] >= 0.0) & (p.pos[:, 2] < g.bed_height)
    rho0 = case.fluid.rest_density
    head = float(p.pos[fluid, 2].max(initial=0.0)) + 0.5 * case.sph.dx
    # the 2D masses are per unit depth, and so is the section, column_width
    section = g.column_width * (g.column_depth if case.case.dim == 3 else 1.0)
    superficial = -float((p.mass[layer] * p.vel[layer, 2]).sum()) / (rho0 * section
                                                                     * g.bed_height)
    weight = rho0 * seepage_acceleration(case)
    return {"head": head, "superficial_velocity": superficial,
            "decay_rate": superficial / head,
            "permeability": case.fluid.viscosity * superficial * g.bed_height / (weight * head)}


COUPLED_CASE_GAUGES = {
    "settling-grain": ["grain_z", "grain_vz", "grain_slip_vz", "grain_porosity"],
    "hindered-settling": ["mean_grain_vz", "mean_fluid_vz_at_grains", "mean_slip_vz",
                          "mean_porosity"],
    "still-water-bed": ["u_max", "grain_disp_max", "grains_moved", "p_bed",
                        "fluid_depth_into_bed", "front_x"],
    "seepage": ["head", "superficial_velocity", "decay_rate", "permeability"],
}

"""Gauges of the grains written to series.csv: the generic ones and each grains case's own."""
import numpy as np

from ..dem.packing import porosity

GRAIN_DIAGNOSTIC_NAMES = ["n_grains", "grain_kinetic_energy", "grain_rotational_energy",
                          "grain_potential_energy", "grain_elastic_energy", "grain_max_speed",
                          "contacts_per_grain", "broken_bonds", "sleeping_grains",
                          "grain_sleeps", "grain_wakes"]


def grain_diagnostics(system) -> dict:
    free = system.free()
    speeds = system.speeds()
    return {"n_grains": int(free.sum()), **system.energies(),
            "grain_max_speed": float(speeds.max(initial=0.0)),
            "contacts_per_grain": float(system.contact_count[free].mean()) if free.any() else 0.0,
            "broken_bonds": system.broken_bonds,
            # dem.sleeping (dem/sleep.py): asleep now, and the sleeps and wakes so far
            "sleeping_grains": system.sleep.sleeping, "grain_sleeps": system.sleep.sleeps,
            "grain_wakes": system.sleep.wakes}


def deposit_front(system, bin_width: float) -> float:
    """Runout of a granular deposit: the far end of the grains that stay connected to the back
    wall. Columns of width bin_width are scanned from x = 0; the first empty column ends the
    deposit, so grains thrown ahead alone do not count."""
    g = system.grains
    x = g.pos[:, 0]
    if not len(x):
        return float("nan")
    bins = np.floor(np.maximum(x, 0.0) / bin_width).astype(np.int64)
    occupied = np.bincount(bins)
    empty = np.flatnonzero(occupied == 0)
    last = (empty[0] - 1) if len(empty) else len(occupied) - 1
    connected = bins <= last
    return float(np.max(x[connected] + g.radius[connected]))


class GrainGauges:
    """Each grains case's own gauges."""

    def __init__(self, case, scene_info: dict):
        self.case = case
        self.info = scene_info

    def names(self) -> list:
        return GRAIN_CASE_GAUGES.get(self.case.geometry.kind, [])

    def values(self, sim) -> dict:
        kind = self.case.geometry.kind
        system = sim.grains
        g = system.grains
        if kind == "grain-impact":
            return {"grain_z": float(g.pos[0, 2]), "grain_vz": float(g.vel[0, 2]),
                    "contact_time": float(system.last_contact_duration[0])}
        if kind == "incline":
            downslope = np.array(self.case.geometry.downslope)
            along = float(g.pos[0] @ downslope)
            speed = float(g.vel[0] @ downslope)
            # the grain starts at rest at t = 0: its mean acceleration is u / t
            accel = speed / sim.time if sim.time > 0 else float("nan")
            return {"grain_s": along, "grain_us": speed, "grain_ax": accel,
                    "grain_spin": float(g.omega[0, 1])}
        if kind == "column-collapse":
            geo = self.case.geometry
            front = deposit_front(system, self.case.grains.diameter)
            return {"runout": front, "runout_ratio": (front - geo.column_width) / geo.column_width,
                    "final_height": float(np.max(g.pos[:, 2] + g.radius))}
        if kind == "bed":
            geo = self.case.geometry
            dim = self.case.case.dim
            hi = (geo.bed_length, geo.bed_depth if dim == 3 else 0.0, geo.bed_height)
            return {"bed_top": float(np.max(g.pos[:, 2] + g.radius)),
                    "porosity": porosity(g, (0.0, 0.0, 0.0), hi, dim, self.case.grains.diameter)}
        return {}


GRAIN_CASE_GAUGES = {"grain-impact": ["grain_z", "grain_vz", "contact_time"],
                     "incline": ["grain_s", "grain_us", "grain_ax", "grain_spin"],
                     "column-collapse": ["runout", "runout_ratio", "final_height"],
                     "bed": ["bed_top", "porosity"]}

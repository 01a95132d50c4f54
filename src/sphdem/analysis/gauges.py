"""Gauges written to series.csv: the generic diagnostics and each case's own."""
import numpy as np

from ..sph.drivers import shepard_probe
from ..state import FLUID


def diagnostics(sim) -> dict:
    """Time, step, energies, speeds and the mass balance, for every case."""
    p = sim.particles
    fluid = p.kind == FLUID
    m = p.mass[fluid]
    v = p.vel[fluid]
    g = sim.gravity
    kinetic = 0.5 * float(np.sum(m * np.einsum("ij,ij->i", v, v)))
    potential = -float(np.sum(m * (p.pos[fluid] @ g)))
    return {
        "time": sim.time, "step": sim.step, "dt": sim.last_dt,
        "n_fluid": int(fluid.sum()),
        "kinetic_energy": kinetic, "potential_energy": potential,
        "max_speed": float(np.sqrt(np.einsum("ij,ij->i", v, v).max())) if len(v) else 0.0,
        "fluid_mass": float(m.sum()), "outflow_mass": sim.outflow_mass,
        "outflow_count": sim.outflow_count, "drained_mass": sim.drained_mass,
    }


def probe_pressure(sim, point) -> float:
    p = sim.particles
    intrinsic = p.rho / p.porosity  # the hydrostatic share takes the water's own density
    return float(shepard_probe(np.asarray(point, float), p.pos, intrinsic, p.pressure, p.kind,
                               sim.box, sim.sph_params))


def front_position(sim) -> float:
    """Surge front: the largest x of the fluid plus half a spacing (a particle fills dx)."""
    p = sim.particles
    x = p.pos[p.kind == FLUID, 0]
    return float(x.max() + 0.5 * sim.case.sph.dx) if len(x) else float("nan")


def channel_profile(sim, bins: int | None = None):
    """Velocity profile u(z) across the channel, averaged over each lattice row."""
    p = sim.particles
    fluid = p.kind == FLUID
    d = sim.case.geometry.half_width
    dx = sim.case.sph.dx
    n = bins or int(round(2 * d / dx))
    z = p.pos[fluid, 2]
    u = p.vel[fluid, 0]
    edges = np.linspace(-d, d, n + 1)
    idx = np.clip(np.digitize(z, edges) - 1, 0, n - 1)
    count = np.bincount(idx, minlength=n)
    zsum = np.bincount(idx, weights=z, minlength=n)
    usum = np.bincount(idx, weights=u, minlength=n)
    ok = count > 0
    return zsum[ok] / count[ok], usum[ok] / count[ok]


def case_gauges(sim) -> dict:
    kind = sim.case.geometry.kind
    if kind == "hydrostatic":
        return {"p_bottom": probe_pressure(sim, sim.scene.probes["p_bottom"])}
    if kind == "dam-break":
        return {"front_x": front_position(sim)}
    if kind == "channel":
        z, u = channel_profile(sim)
        return {"u_centre": float(np.interp(0.0, z, u)) if len(z) else float("nan")}
    return {}


CASE_GAUGE_NAMES = {"hydrostatic": ["p_bottom"], "dam-break": ["front_x"], "channel": ["u_centre"]}
DIAGNOSTIC_NAMES = ["time", "step", "dt", "n_fluid", "kinetic_energy", "potential_energy",
                    "max_speed", "fluid_mass", "outflow_mass", "outflow_count",
                    "drained_mass"]

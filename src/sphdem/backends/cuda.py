"""The CUDA backend (numba-cuda): one GPU thread per particle, running the CPU backend's
particle bodies and laws (backends/device.py says how they are reused, not copied).

It implements the fluid's names of the interface (backends/cpu.py): fluid_pressure,
wall_state, strain_rate_and_viscosity, fluid_rates, integrate_fluid, symplectic_predict,
symplectic_correct, fluid_extrema, cell_sort and fill_neighbor_table. PHASES says so, and a
case with grains on this backend is refused when the simulation is built (simulation.py).

Where the data live: each call copies its arrays to the device and the arrays it writes back
(device.Transfers). The cell sort (a counting sort) runs on the host and its result is copied.
Keeping the state on the device between outputs is the next step (docs/architecture.md).
"""
import numpy as np

from ..neighbors import cell_sort, fill_row
from ..sph.drivers import (particle_pressure, particle_rates, particle_viscous_state,
                           wall_particle_state)
from ..sph.integrators import (correct_particle, predict_particle, verlet_particle,
                               wrap_periodic)
from ..state import FLUID
from ..timestep import particle_extrema
from .device import (THREADS_PER_BLOCK, Transfers, blocks, cuda_module, device_body,
                     require_gpu)

cuda = cuda_module()


def check_ready() -> None:
    """Refuse a run where no GPU is visible (backends.backend_for calls it)."""
    require_gpu(cuda)


#: the phases of a step this backend runs (backends/cpu.py: fluid, grains, coupling)
PHASES = frozenset({"fluid"})

_pressure = device_body(particle_pressure)
_wall = device_body(wall_particle_state)
_viscous = device_body(particle_viscous_state)
_rates = device_body(particle_rates)
_verlet = device_body(verlet_particle)
_predict = device_body(predict_particle)
_correct = device_body(correct_particle)
_wrap = device_body(wrap_periodic)
_extrema = device_body(particle_extrema)
_fill_row = device_body(fill_row)

#: the interface names this backend implements (backends/cpu.py documents them)
__all__ = ["fluid_pressure", "wall_state", "strain_rate_and_viscosity", "fluid_rates",
           "integrate_fluid", "symplectic_predict", "symplectic_correct", "fluid_extrema",
           "cell_sort", "fill_neighbor_table"]


# ---- kernels: thread i runs particle i's body and stores what it returns -------------------
@cuda.jit
def _pressure_kernel(fluid, prm):
    i = cuda.grid(1)
    if i < fluid.kind.shape[0] and fluid.kind[i] == FLUID:
        fluid.pressure[i] = _pressure(i, fluid, prm)


@cuda.jit
def _wall_kernel(fluid, pairs, box, wall_acc, prm):
    w = cuda.grid(1)
    if w < fluid.kind.shape[0] and fluid.kind[w] != FLUID:
        p_w, rho_w, gx, gy, gz = _wall(w, fluid, pairs, box, wall_acc, prm)
        fluid.pressure[w] = p_w
        fluid.rho[w] = rho_w
        fluid.ghost_vel[w, 0] = gx
        fluid.ghost_vel[w, 1] = gy
        fluid.ghost_vel[w, 2] = gz


@cuda.jit
def _viscous_kernel(fluid, pairs, box, prm, rhe):
    i = cuda.grid(1)
    if i < fluid.kind.shape[0]:
        (rate, mu, sxx, syy, szz, sxy, sxz, syz, wxy, wxz,
         wyz) = _viscous(i, fluid, pairs, box, prm, rhe)
        fluid.shear_rate[i] = rate
        fluid.viscosity[i] = mu
        stress = fluid.stress
        stress[i, 0] = sxx
        stress[i, 1] = syy
        stress[i, 2] = szz
        stress[i, 3] = sxy
        stress[i, 4] = sxz
        stress[i, 5] = syz
        fluid.spin[i, 0] = wxy
        fluid.spin[i, 1] = wxz
        fluid.spin[i, 2] = wyz


@cuda.jit
def _rates_kernel(fluid, pairs, box, prm):
    i = cuda.grid(1)
    if i < fluid.kind.shape[0] and fluid.kind[i] == FLUID:
        dr, ax, ay, az, pax, pay, paz = _rates(i, fluid, pairs, box, prm)
        fluid.drho[i] = dr
        fluid.acc[i, 0] = ax
        fluid.acc[i, 1] = ay
        fluid.acc[i, 2] = az
        fluid.pressure_acc[i, 0] = pax
        fluid.pressure_acc[i, 1] = pay
        fluid.pressure_acc[i, 2] = paz


@cuda.jit(device=True)
def _store_motion(fluid, i, x0, x1, x2, v0, v1, v2, lo, box):
    """Store particle i's new position (wrapped on periodic axes) and velocity."""
    fluid.pos[i, 0] = _wrap(x0, lo[0], box[0])
    fluid.pos[i, 1] = _wrap(x1, lo[1], box[1])
    fluid.pos[i, 2] = _wrap(x2, lo[2], box[2])
    fluid.vel[i, 0] = v0
    fluid.vel[i, 1] = v1
    fluid.vel[i, 2] = v2


@cuda.jit
def _verlet_kernel(fluid, previous, dt, euler, lo, box):
    i = cuda.grid(1)
    if i < fluid.kind.shape[0] and fluid.kind[i] == FLUID:
        rho_new, x0, x1, x2, v0, v1, v2 = _verlet(i, fluid, previous, dt, euler)
        previous.rho[i] = fluid.rho[i]
        fluid.rho[i] = rho_new
        for d in range(3):
            previous.vel[i, d] = fluid.vel[i, d]
        _store_motion(fluid, i, x0, x1, x2, v0, v1, v2, lo, box)


@cuda.jit
def _predict_kernel(fluid, start, dt, lo, box):
    i = cuda.grid(1)
    if i < fluid.kind.shape[0] and fluid.kind[i] == FLUID:
        rho_half, x0, x1, x2, v0, v1, v2 = _predict(i, fluid, dt)
        start.rho[i] = fluid.rho[i]
        fluid.rho[i] = rho_half
        for d in range(3):
            start.pos[i, d] = fluid.pos[i, d]
            start.vel[i, d] = fluid.vel[i, d]
        _store_motion(fluid, i, x0, x1, x2, v0, v1, v2, lo, box)


@cuda.jit
def _correct_kernel(fluid, start, dt, lo, box):
    i = cuda.grid(1)
    if i < fluid.kind.shape[0] and fluid.kind[i] == FLUID:
        rho_new, x0, x1, x2, v0, v1, v2 = _correct(i, fluid, start, dt)
        fluid.rho[i] = rho_new
        _store_motion(fluid, i, x0, x1, x2, v0, v1, v2, lo, box)


@cuda.jit
def _extrema_kernel(acc, vel, viscosity, rho, kind, largest):
    i = cuda.grid(1)
    if i < kind.shape[0] and kind[i] == FLUID:
        a_i, v_i, nu_i = _extrema(i, acc, vel, viscosity, rho)
        cuda.atomic.max(largest, 0, a_i)
        cuda.atomic.max(largest, 1, v_i)
        cuda.atomic.max(largest, 2, nu_i)


@cuda.jit
def _fill_kernel(query_pos, target_pos, cells, cutoff2, exclude_self, pairs):
    i = cuda.grid(1)
    if i < query_pos.shape[0]:
        pairs.counts[i] = _fill_row(i, query_pos, target_pos, cells, cells.box_length, cutoff2,
                                    exclude_self, pairs.table)


# ---- the interface --------------------------------------------------------------------------
def _launch(kernel, n: int):
    """The kernel configured for n threads, one per item."""
    return kernel[blocks(n), THREADS_PER_BLOCK]


def _n(fluid) -> int:
    return fluid.kind.shape[0]


def fluid_pressure(fluid, prm):
    t = Transfers(cuda)
    _launch(_pressure_kernel, _n(fluid))(t.to_device(fluid), prm)
    t.to_host(fluid.pressure)


def wall_state(fluid, pairs, box, wall_acc, prm):
    t = Transfers(cuda)
    _launch(_wall_kernel, _n(fluid))(*t.to_device((fluid, pairs, box, wall_acc)), prm)
    t.to_host(fluid.pressure, fluid.rho, fluid.ghost_vel)


def strain_rate_and_viscosity(fluid, pairs, box, prm, rhe):
    t = Transfers(cuda)
    _launch(_viscous_kernel, _n(fluid))(*t.to_device((fluid, pairs, box)), prm, rhe)
    t.to_host(fluid.shear_rate, fluid.viscosity, fluid.stress, fluid.spin)


def fluid_rates(fluid, pairs, box, prm):
    t = Transfers(cuda)
    _launch(_rates_kernel, _n(fluid))(*t.to_device((fluid, pairs, box)), prm)
    t.to_host(fluid.drho, fluid.acc, fluid.pressure_acc)


def integrate_fluid(fluid, previous, dt, euler, lo, box):
    t = Transfers(cuda)
    fluid_d, previous_d, lo_d, box_d = t.to_device((fluid, previous, lo, box))
    _launch(_verlet_kernel, _n(fluid))(fluid_d, previous_d, dt, euler, lo_d, box_d)
    t.to_host(fluid.pos, fluid.vel, fluid.rho, previous.vel, previous.rho)


def symplectic_predict(fluid, start, dt, lo, box):
    t = Transfers(cuda)
    fluid_d, start_d, lo_d, box_d = t.to_device((fluid, start, lo, box))
    _launch(_predict_kernel, _n(fluid))(fluid_d, start_d, dt, lo_d, box_d)
    t.to_host(fluid.pos, fluid.vel, fluid.rho, start.pos, start.vel, start.rho)


def symplectic_correct(fluid, start, dt, lo, box):
    t = Transfers(cuda)
    fluid_d, start_d, lo_d, box_d = t.to_device((fluid, start, lo, box))
    _launch(_correct_kernel, _n(fluid))(fluid_d, start_d, dt, lo_d, box_d)
    t.to_host(fluid.pos, fluid.vel, fluid.rho)


def fluid_extrema(acc, vel, viscosity, rho, kind):
    t = Transfers(cuda)
    largest = np.zeros(3)
    _launch(_extrema_kernel, kind.shape[0])(*t.to_device((acc, vel, viscosity, rho, kind,
                                                          largest)))
    t.to_host(largest)
    return float(largest[0]), float(largest[1]), float(largest[2])


def fill_neighbor_table(query_pos, target_pos, cells, cutoff, exclude_self, pairs):
    t = Transfers(cuda)
    query_d, target_d, cells_d, pairs_d = t.to_device((query_pos, target_pos, cells, pairs))
    _launch(_fill_kernel, query_pos.shape[0])(query_d, target_d, cells_d, cutoff * cutoff,
                                              exclude_self, pairs_d)
    t.to_host(pairs.table, pairs.counts)
    return int(pairs.counts.max()) if pairs.counts.shape[0] else 0

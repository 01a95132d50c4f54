"""The coupling's record and bundles, as Numba passes them: the constants and switches of
[coupling] (built once from the case), the fields from the fluid at the grains, and the forces
on the grains."""
from collections import namedtuple

#: [coupling] as the loops take it (coupler.coupling_params builds it from the section)
CouplingParams = namedtuple("CouplingParams", [
    "dim",
    "buoyancy",  # 1: Eq. 33 on
    "buoyancy_mode",  # laws.BUOYANCY_FIT / _WATER / _AUTO
    "viscous_term",  # 1: Eq. 34 on
    "porosity_floor",
    "rest_density",  # rho0 of the water [kg/m^3]
    "displaced_weight",  # 1: the water a grain displaces is taken off the water's weight
    "fluid_side_scale",  # 1/t in 2D (per unit depth), 1 in 3D
    "bed_shelter",  # 1: the bed's boundary particles count as water at rest in u_bar
    "porosity_form",  # laws.POROSITY_KERNEL (paper) / POROSITY_MIXTURE (averaged)
    "drag_viscosity",  # 0: the drag takes mu_bar at the grain (Eq. 31); > 0: this [Pa s]
    # > 0: mu_bar is the suspension's, the kernel mean of Eq. 16 with mu_eff = this mu0
    # (no yield part); 0: the kernel mean of the fluid's own viscosity field
    "suspension_viscosity",
    "drag",  # drag.DRAG_CODES: the closure the force loop is compiled for
])

#: the fields from the fluid at the grains with fluid in reach (row n is grain active[n]);
#: pair_weight[n, m] is W of the pair in slot m of row n of the grain->fluid table (0 for a
#: boundary particle), taken once by grain_fluid_fields for the scatters of the same update
GrainFluidFields = namedtuple("GrainFluidFields", [
    "fluid_sum", "u_bar", "rho_bar", "mu_bar", "grad_p", "laplacian_u", "pressure_acc",
    "fluid_neighbours", "eps_bar", "pair_weight"])

#: the fluid's forces on every grain, and the parts kept for the outputs
GrainFluidForces = namedtuple("GrainFluidForces", ["porosity", "slip", "buoyancy", "force"])

"""The coupling's bundles, as Numba passes them, and the derived fields of its record: the
constants and switches of [coupling] (built once from the case, case/records.py), the fields
from the fluid at the grains, and the forces on the grains."""
from collections import namedtuple

#: the fields of the coupling's record (case/records.CouplingParams) that are not [coupling]
#: keys as given: each is derived from keys or comes from another section. The record's other
#: fields are the [coupling] keys that the schema marks LOOPS (buoyancy, viscous_term,
#: bed_shelter, porosity_floor, displaced_weight), under their own names
COUPLING_DERIVED_FIELDS = (
    "dim",
    "buoyancy_mode",  # laws.BUOYANCY_FIT / _WATER / _AUTO, from coupling.buoyancy_gradient
    "rest_density",  # rho0 of the water [kg/m^3], fluid.rest_density
    "fluid_side_scale",  # 1/t in 2D (per unit depth, t = coupling.slab_thickness), 1 in 3D
    "porosity_form",  # laws.POROSITY_KERNEL (paper) / POROSITY_MIXTURE (averaged)
    "drag_viscosity",  # 0: the drag takes mu_bar at the grain (Eq. 31); > 0: this [Pa s]
    # > 0: mu_bar is the suspension's, the kernel mean of Eq. 16 with mu_eff = this mu0
    # (no yield part); 0: the kernel mean of the fluid's own viscosity field
    "suspension_viscosity",
    "drag",  # drag.DRAG_CODES: the closure the force loop is compiled for
)

#: the fields from the fluid at the grains with fluid in reach (row n is grain active[n]);
#: pair_weight[n, m] is W of the pair in slot m of row n of the grain->fluid table (0 for a
#: boundary particle), taken once by grain_fluid_fields for the scatters of the same update
GrainFluidFields = namedtuple("GrainFluidFields", [
    "fluid_sum", "u_bar", "rho_bar", "mu_bar", "grad_p", "laplacian_u", "pressure_acc",
    "fluid_neighbours", "eps_bar", "pair_weight"])

#: the fluid's forces on every grain, and the parts kept for the outputs
GrainFluidForces = namedtuple("GrainFluidForces", ["porosity", "slip", "buoyancy", "force"])

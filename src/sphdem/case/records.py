"""The DEM's and the coupling's records, as the compiled loops take them, made from the schema.

A [dem], [bonds] or [coupling] key that the loops read as it is given is marked LOOPS in its
schema module; it becomes the record's field of the same name ("bond_" + key for the bonds).
The records' other fields are derived from keys (dem/params.DEM_DERIVED_FIELDS,
coupling/params.COUPLING_DERIVED_FIELDS) and are filled here and by grain_builders.dem_params.
Such a key is written once, in the schema, plus where a loop reads it (docs/architecture.md,
"Bundles and records")."""
from collections import namedtuple

from ..coupling.drag import drag_code
from ..coupling.laws import BUOYANCY_AUTO, BUOYANCY_FIT, BUOYANCY_WATER, POROSITY_KERNEL
from ..coupling.params import COUPLING_DERIVED_FIELDS
from ..dem.params import DEM_DERIVED_DEFAULTS, DEM_DERIVED_FIELDS
from .coupled_schema import CouplingSection
from .dem_schema import BondsSection, DemSection

#: the prefix of the [bonds] keys in the DEM's record
BOND_PREFIX = "bond_"

#: the DEM's record: the marked keys, then the derived fields
DemParams = namedtuple(
    "DemParams",
    DemSection.loop_keys() + tuple(BOND_PREFIX + key for key in BondsSection.loop_keys())
    + DEM_DERIVED_FIELDS,
    defaults=DEM_DERIVED_DEFAULTS)


def dem_record(case, derived: dict) -> DemParams:
    """The record of a case: its marked [dem] and [bonds] keys, and the derived fields given."""
    return DemParams(**case.dem.loop_values(), **case.bonds.loop_values(BOND_PREFIX), **derived)


#: the coupling's record: the marked keys, then the derived fields
CouplingParams = namedtuple("CouplingParams",
                            CouplingSection.loop_keys() + COUPLING_DERIVED_FIELDS)
#: coupling.buoyancy_gradient -> the record's buoyancy_mode
BUOYANCY_MODES = {"fit": BUOYANCY_FIT, "water": BUOYANCY_WATER, "auto": BUOYANCY_AUTO}


def coupling_record(case) -> CouplingParams:
    """The coupling's record of a coupled case, for the paper's model (the averaged model's
    class replaces the fields its equations change: coupling/averaged.py). drag_viscosity
    'auto' is the suspension's for the paper's model (Eq. 31 with Eq. 16 on mu0: the same as
    'mixture' for a Newtonian fluid) and the water's for the averaged one, whose equations
    carry the grains themselves: mu_mix in the drag would count the suspension's hindrance
    twice (docs/model.md)."""
    section = case.coupling
    dim = case.case.dim
    choice = section.drag_viscosity
    if choice == "auto":
        choice = "water" if section.model == "averaged" else "suspension"
    water_viscosity = case.fluid.viscosity
    return CouplingParams(
        **section.loop_values(), dim=dim,
        buoyancy_mode=BUOYANCY_MODES[section.buoyancy_gradient],
        rest_density=case.fluid.rest_density,
        fluid_side_scale=1.0 / section.slab(case.grains.diameter) if dim == 2 else 1.0,
        porosity_form=POROSITY_KERNEL,
        drag_viscosity=water_viscosity if choice == "water" else 0.0,
        suspension_viscosity=water_viscosity if choice == "suspension" else 0.0,
        drag=drag_code(section.drag))

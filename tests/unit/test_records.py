"""The records the loops take (case/records.py): a key marked LOOPS in the schema reaches its
record as given, and every field of a record is read by a loop (no dead key, no field a loop
reads that the record lacks)."""
import pathlib
import re

import pytest

import sphdem
from sphdem.case.grain_builders import dem_params
from sphdem.case.records import BOND_PREFIX, CouplingParams, DemParams, coupling_record
from sphdem.case.schema import load_case
from sphdem.coupling.params import COUPLING_DERIVED_FIELDS
from sphdem.dem.params import DEM_DERIVED_FIELDS

SRC = pathlib.Path(sphdem.__file__).parent


def fields_read(package: str, name: str) -> set:
    """Every `name.field` written in the modules of one package of src/sphdem."""
    found = set()
    for path in (SRC / package).glob("*.py"):
        found |= set(re.findall(rf"\b{name}\.([a-z_][a-z0-9_]*)", path.read_text()))
    return found


@pytest.mark.parametrize("record, package, name", [(DemParams, "dem", "prm"),
                                                   (CouplingParams, "coupling", "cprm")])
def test_every_field_of_a_record_is_read_by_a_loop_and_no_other(record, package, name):
    read = fields_read(package, name) - {"_replace"}
    assert read == set(record._fields), (sorted(read - set(record._fields)),
                                         sorted(set(record._fields) - read))


def test_the_marked_keys_reach_the_records_as_given():
    """Keys set away from their defaults come out in the records under their own names
    (a bool as 0 / 1); the derived fields are the named list and no key."""
    case = load_case("wall-jet", ["case.preset=coarse", "dem.friction=0.37",
                                  "dem.rolling_friction=0.05", "dem.rotation=false",
                                  "bonds.shear_strength=0.002", "coupling.porosity_floor=0.3",
                                  "coupling.viscous_term=true", "coupling.bed_shelter=false"])
    dem = dem_params(case)
    assert (dem.friction, dem.rolling_friction, dem.rotation) == (0.37, 0.05, 0)
    assert getattr(dem, BOND_PREFIX + "shear_strength") == 0.002
    coupling = coupling_record(case)
    assert (coupling.porosity_floor, coupling.viscous_term, coupling.bed_shelter) == (0.3, 1, 0)
    assert set(DEM_DERIVED_FIELDS) <= set(DemParams._fields)
    assert set(COUPLING_DERIVED_FIELDS) <= set(CouplingParams._fields)
    marked = set(DemParams._fields) - set(DEM_DERIVED_FIELDS)
    assert {"friction", "normal_stiffness", BOND_PREFIX + "normal_stiffness"} <= marked

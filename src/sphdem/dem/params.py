"""The constants the DEM drivers need, in a named tuple that Numba passes by value, and the
bundles of the DEM's arrays that the loops take."""
from collections import namedtuple

#: per grain, what its contacts add up: the count of contacts and of those on the Coulomb limit
ContactTallies = namedtuple("ContactTallies", ["contacts", "sliding"])
#: the half contact list: partners, their tangential springs and whether a spring holds a value
ContactRows = namedtuple("ContactRows", ["table", "counts", "shear", "active"])
#: the rows of the half contact list a pass visits, slab by slab: the grains of slab s are
#: grains[start[s]:start[s + 1]] (contacts.SlabLayout.order, SlabRows.order)
SlabOrder = namedtuple("SlabOrder", ["grains", "start"])
#: the plane walls: a point, the inward normal, the velocity and the box of each wall
WallArrays = namedtuple("WallArrays", ["point", "normal", "velocity", "lo", "hi"])
#: the wall springs of the grains near a wall: the row of each grain (-1: none), and per row and
#: wall whether it is near, the spring and the contact's age
WallRows = namedtuple("WallRows", ["row", "near", "shear", "age"])
#: which contacts a force pass takes (substeps.py): `wanted` = ALL_PAIRS, or a step class (COARSE:
#: both grains coarse; FINE: at least one grain fine, by `step_class`, one int8 per grain)
PairSelection = namedtuple("PairSelection", ["step_class", "wanted"])
#: PairSelection.wanted: every contact (step_class is not read)
ALL_PAIRS = -1
#: the step classes of the grains (substeps.py)
COARSE = 0
FINE = 1
#: what a force pass adds up per grain (the slow or the fast part of substeps.BySize, or the
#: grains' own totals): force, torque, elastic energy, contact and sliding counts
ForceSums = namedtuple("ForceSums", ["force", "torque", "energy", "contacts", "sliding"])
#: the bonds: per grain, its partners' ids (-1: none), rest lengths, intact flags, shear springs
BondRows = namedtuple("BondRows", ["partner", "length", "intact", "shear"])

#: the fields of the DEM's record (case/records.DemParams) that are not keys as given: each is
#: derived from keys (its comment says how) or comes from another section. The record's other
#: fields are the [dem] and [bonds] keys that the schema marks LOOPS, under their own names
#: (bonds: "bond_" + key), so that such a key is written once, in case/dem_schema.py
DEM_DERIVED_FIELDS = (
    "tangential_stiffness",  # K^s [N/m]: dem.tangential_stiffness, default K^n
    "damping_factor",  # beta of the restitution law, from dem.restitution; used when
    # fixed_dashpot < 0
    "fixed_dashpot",  # eta^n [N s/m]: dem.normal_damping (>= 0), or -1: from the restitution
    "dim",  # case.dim
    "gx", "gy", "gz",  # [gravity]; gy = 0 in 2D
    "global_damping",  # c of a force -c m v [1/s]; only the bed builder uses it
    # dem.contact = "hertz-mindlin" (hertz.py); zero for the linear law
    "contact_modulus", "contact_shear_modulus",  # E*, G* of two grains [Pa]
    "wall_contact_modulus", "wall_contact_shear_modulus",  # E*, G* of a grain and a wall [Pa]
    "hertz_damping",  # alpha of the Tsuji damping, from the restitution
)
#: the defaults of the last derived fields (the Hertz-Mindlin ones: zero for the linear law)
DEM_DERIVED_DEFAULTS = (0.0, 0.0, 0.0, 0.0, 0.0)

"""The constants the DEM drivers need, in a named tuple that Numba passes by value, and the
bundles of the DEM's arrays that the loops take."""
from collections import namedtuple

#: per grain, what its contacts add up: the count of contacts and of those on the Coulomb limit
ContactTallies = namedtuple("ContactTallies", ["contacts", "sliding"])
#: the half contact list: partners, their tangential springs and whether a spring holds a value
ContactRows = namedtuple("ContactRows", ["table", "counts", "shear", "active"])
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
#: the bonds: per grain, its partners' ids (-1: none), rest lengths, intact flags, shear springs
BondRows = namedtuple("BondRows", ["partner", "length", "intact", "shear"])

DemParams = namedtuple("DemParams", [
    "normal_stiffness",  # K^n [N/m]
    "tangential_stiffness",  # K^s [N/m]
    "damping_factor",  # beta of the restitution law; used when fixed_dashpot < 0
    "fixed_dashpot",  # eta^n [N s/m] given directly (>= 0), or -1: from the restitution
    "tangential_damping_ratio",  # eta^s / eta^n
    "friction",  # mu
    "rolling_friction",  # mu_r (0: off)
    "limit_damping",  # 1: the normal force never pulls (clamped at 0)
    "rotation",  # 1: grains rotate; 0: rotation locked
    "dim",
    "gx", "gy", "gz",
    "global_damping",  # c of a force -c m v [1/s]; only the bed builder uses it
    "bond_normal_stiffness", "bond_shear_stiffness",  # [N/m]
    "bond_normal_strength", "bond_shear_strength",  # [N]
    # dem.contact = "hertz-mindlin" (hertz.py); zero for the linear law
    "contact_modulus", "contact_shear_modulus",  # E*, G* of two grains [Pa]
    "wall_contact_modulus", "wall_contact_shear_modulus",  # E*, G* of a grain and a wall [Pa]
    "hertz_damping",  # alpha of the Tsuji damping, from the restitution
], defaults=(0.0, 0.0, 0.0, 0.0, 0.0))

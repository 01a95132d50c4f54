"""The constants the SPH drivers need, packed in a named tuple that Numba passes by value."""
from collections import namedtuple

NONE = 0
MORRIS = 1
#: div(2 mu e) = div(mu grad v) + div(mu grad v^T): the first part by the Morris pair form, the
#: second by the double summation of the stress tensor mu grad v^T (docs/model.md)
STRESS = 2
#: div(2 mu e) by the double summation of tau = 2 mu e alone (the paper's Eq. 5 taken literally;
#: its second derivative spans 2h and leaves the odd-even mode of a lattice undamped)
STRESS_DOUBLE_SUM = 3
VISCOUS_OPERATORS = {"none": NONE, "morris": MORRIS, "stress": STRESS,
                     "stress-double-sum": STRESS_DOUBLE_SUM}
#: the operators that need the strain-rate pass before the momentum pass
STRESS_OPERATORS = (STRESS, STRESS_DOUBLE_SUM)

#: the pair viscosity mu_ij of the Morris term: (mu_i + mu_j)/2 or 2 mu_i mu_j/(mu_i + mu_j)
PAIR_VISCOSITY_ARITHMETIC = 0
PAIR_VISCOSITY_HARMONIC = 1
PAIR_VISCOSITIES = {"arithmetic": PAIR_VISCOSITY_ARITHMETIC, "harmonic": PAIR_VISCOSITY_HARMONIC}

DIFFUSION_NONE = 0
DIFFUSION_MOLTENI = 1
DIFFUSION_FOURTAKAS = 2
DIFFUSION_FORMS = {"none": DIFFUSION_NONE, "molteni": DIFFUSION_MOLTENI,
                   "fourtakas": DIFFUSION_FOURTAKAS}

#: the pressure term of Eq. 5: m_j (P_i/rho_i^2 + P_j/rho_j^2) (the paper's) or
#: m_j (P_i + P_j)/(rho_i rho_j) (the averaged coupling's: no P grad(rho) pair of large terms
#: to cancel where eps rho changes over h, docs/model.md)
PRESSURE_DENSITY_SQUARED = 0
PRESSURE_DENSITY_PRODUCT = 1

#: the body force in the wall pressure's hydrostatic extrapolation (Adami et al. 2012 Eq. 27):
#: gravity alone (the paper's), or every body force on the water, gravity and the grains'
#: reaction (the averaged coupling's: in its pores the reaction is part of what the pressure
#: balances, and a wall that does not see it lets the grains press the water into it)
WALL_BODY_GRAVITY = 0
WALL_BODY_ALL = 1

YIELD_NONE = 0
YIELD_CONSTANT = 1
YIELD_MOHR_COULOMB = 2
YIELD_MODELS = {"none": YIELD_NONE, "constant": YIELD_CONSTANT, "mohr-coulomb": YIELD_MOHR_COULOMB}

#: the fields of SphParams that pick a model, each a seam: a pair loop compiled for one set of
#: them (sph/specialise.py) takes them as constants, so that the other models' branches fall
#: away. They are SphParams' last fields.
MODEL_FIELDS = ("kernel_id", "diffusion_form", "viscous_operator", "pressure_form",
                "wall_body_force", "pair_viscosity")

SphParams = namedtuple("SphParams", [
    "h", "alpha_d",
    "rest_density", "stiffness_b", "eos_exponent", "sound_speed", "background_pressure",
    "delta", "artificial_alpha",
    "gx", "gy", "gz",
    *MODEL_FIELDS,
], defaults=[PRESSURE_DENSITY_SQUARED, WALL_BODY_GRAVITY, PAIR_VISCOSITY_ARITHMETIC])

#: the number of SphParams' fields before its model choices
NUMBER_FIELDS = len(SphParams._fields) - len(MODEL_FIELDS)

RheologyParams = namedtuple("RheologyParams", [
    "plastic_viscosity", "yield_model", "yield_stress", "regularisation",
    "cohesion", "friction_coefficient", "max_viscosity",
], defaults=[0.0])

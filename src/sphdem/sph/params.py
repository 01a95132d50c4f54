"""The constants the SPH drivers need, packed in a named tuple that Numba passes by value."""
from collections import namedtuple

NONE = 0
MORRIS = 1
STRESS = 2
VISCOUS_OPERATORS = {"none": NONE, "morris": MORRIS, "stress": STRESS}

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

YIELD_NONE = 0
YIELD_CONSTANT = 1
YIELD_MOHR_COULOMB = 2
YIELD_MODELS = {"none": YIELD_NONE, "constant": YIELD_CONSTANT, "mohr-coulomb": YIELD_MOHR_COULOMB}

SphParams = namedtuple("SphParams", [
    "kernel_id", "h", "alpha_d",
    "rest_density", "stiffness_b", "eos_exponent", "sound_speed", "background_pressure",
    "diffusion_form", "delta", "artificial_alpha", "viscous_operator",
    "gx", "gy", "gz",
    "pressure_form",
], defaults=[PRESSURE_DENSITY_SQUARED])

RheologyParams = namedtuple("RheologyParams", [
    "plastic_viscosity", "yield_model", "yield_stress", "regularisation",
    "cohesion", "friction_coefficient",
])

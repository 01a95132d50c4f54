"""Step limits of the fluid (paper Sec. 2.5, Eqs. 36-37, plus the viscous limit of docs/paper_model.md 2)."""
import math
from dataclasses import dataclass

from numba import njit, prange

from .state import FLUID

#: Morris et al. (1997) viscous stability coefficient: dt_v = 0.125 h^2 rho / mu
VISCOUS_COEFFICIENT = 0.125
#: the paper's velocity rule: the step's speed scale is max(c0, 10 |u|max)
SPEED_RULE_FACTOR = 10.0


@dataclass
class StepLimits:
    force: float
    acoustic: float
    viscous: float
    drag: float = math.inf  # a coupled step: the drag is held fixed through it

    @property
    def dt(self) -> float:
        return min(self.force, self.acoustic, self.viscous, self.drag)

    @property
    def limiting(self) -> str:
        return min(("force", self.force), ("acoustic", self.acoustic),
                   ("viscous", self.viscous), ("drag", self.drag), key=lambda p: p[1])[0]


@njit(cache=True, inline="always")
def particle_extrema(i, acc, vel, viscosity, rho):
    """|a_i|, |v_i| and the kinematic viscosity mu_i / rho_i: particle i's part of the step's
    limits (fluid_extrema's body)."""
    return (math.sqrt(acc[i, 0] ** 2 + acc[i, 1] ** 2 + acc[i, 2] ** 2),
            math.sqrt(vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2), viscosity[i] / rho[i])


@njit(cache=True, parallel=True)
def fluid_extrema(acc, vel, viscosity, rho, kind):
    """Largest |a|, |v| and mu/rho over the fluid particles (parallel max reductions of
    particle_extrema); |a| and |v| are NaN where one particle's is not finite (a max passes a
    NaN over, so the non-finite ones are counted apart)."""
    a_max = 0.0
    v_max = 0.0
    nu_max = 0.0
    non_finite = 0
    for i in prange(acc.shape[0]):
        if kind[i] == FLUID:
            a_i, v_i, nu_i = particle_extrema(i, acc, vel, viscosity, rho)
            a_max = max(a_max, a_i)
            v_max = max(v_max, v_i)
            nu_max = max(nu_max, nu_i)
            if not (math.isfinite(a_i) and math.isfinite(v_i)):
                non_finite += 1
    if non_finite > 0:
        return math.nan, math.nan, nu_max
    return a_max, v_max, nu_max


def fluid_step_limits(h: float, cfl: float, max_acc: float, max_speed: float,
                      sound_speed: float, max_kinematic_viscosity: float) -> StepLimits:
    """dt_f = min(CFL sqrt(h/|a|max), CFL h / max(c0, 10|u|max), 0.125 h^2/nu_max).

    The viscous limit carries its own safety coefficient (Morris 1997), so CFL does not
    multiply it again (a choice against docs/paper_model.md 5, written up in docs/model.md)."""
    force = cfl * math.sqrt(h / max_acc) if max_acc > 0 else math.inf
    acoustic = cfl * h / max(sound_speed, SPEED_RULE_FACTOR * max_speed)
    viscous = (VISCOUS_COEFFICIENT * h * h / max_kinematic_viscosity
               if max_kinematic_viscosity > 0 else math.inf)
    return StepLimits(force, acoustic, viscous)

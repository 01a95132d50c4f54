"""The drag closures of coupling.drag: each against its paper's formula (transcribed here in
force form, independently of the code's per-volume form) and against an external law."""
import math

import pytest

from sphdem.analysis.references import _bisect, richardson_zaki_exponent, terminal_velocity
from sphdem.case.coupled_schema import CouplingSection
from sphdem.case.schema import load_case
from sphdem.coupling.drag import (DRAG_CODES, DRAG_LAWS, beetstra_exchange, di_felice_exchange,
                                  drag_law, no_drag)
from sphdem.coupling.laws import gidaspow_exchange

RHO, MU = 1000.0, 1.0e-3
GRAIN = 2650.0
GRAVITY = 9.81
POINTS = [(eps, re) for eps in (0.4, 0.6, 0.8, 0.95, 1.0) for re in (0.01, 1.0, 30.0, 500.0)]


def slip_for(reynolds, eps, d):
    """|du| giving Re = eps rho d |du| / mu."""
    return reynolds * MU / (eps * RHO * d)


def di_felice_force(eps, slip, d):
    """Di Felice (1994): F = 1/2 Cd rho (pi d^2/4) eps^2 |du|^2 eps^-chi, Cd = (0.63 + 4.8
    Re^-1/2)^2, chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2), Re = eps rho d |du| / mu."""
    re = eps * RHO * d * slip / MU
    cd = (0.63 + 4.8 / math.sqrt(re)) ** 2
    chi = 3.7 - 0.65 * math.exp(-((1.5 - math.log10(re)) ** 2) / 2.0)
    return 0.5 * cd * RHO * math.pi * d * d / 4.0 * eps**2 * slip**2 * eps**-chi


def beetstra_force(eps, slip, d):
    """Beetstra, van der Hoef & Kuipers (2007): F_d = 3 pi mu d U F(phi, Re), U = eps |du| the
    superficial slip, Re = rho d U / mu, phi = 1 - eps, F as their Eq. 9."""
    phi = 1.0 - eps
    u = eps * slip
    re = RHO * d * u / MU
    f = (10.0 * phi / (1.0 - phi) ** 2 + (1.0 - phi) ** 2 * (1.0 + 1.5 * math.sqrt(phi))
         + 0.413 * re / (24.0 * (1.0 - phi) ** 2)
         * (1.0 / (1.0 - phi) + 3.0 * phi * (1.0 - phi) + 8.4 * re**-0.343)
         / (1.0 + 10.0 ** (3.0 * phi) * re ** (-(1.0 + 4.0 * phi) / 2.0)))
    return 3.0 * math.pi * MU * d * u * f


@pytest.mark.parametrize("eps,reynolds", POINTS)
@pytest.mark.parametrize("law,force", [(di_felice_exchange, di_felice_force),
                                       (beetstra_exchange, beetstra_force)],
                         ids=["di-felice", "beetstra"])
def test_closure_is_its_papers_formula(law, force, eps, reynolds):
    d = 0.3e-3
    slip = slip_for(reynolds, eps, d)
    volume = math.pi * d**3 / 6.0
    assert volume * law(eps, slip, d, RHO, MU) * slip == pytest.approx(
        force(eps, slip, d), rel=1e-12)


@pytest.mark.parametrize("law", [gidaspow_exchange, di_felice_exchange, beetstra_exchange],
                         ids=["gidaspow", "di-felice", "beetstra"])
def test_closures_stay_finite_as_the_slip_vanishes(law):
    """A grain at rest in the water: zeta tends to its creeping-flow value, not 0 or inf."""
    for eps in (0.4, 0.9, 1.0):
        tiny, small = law(eps, 0.0, 0.3e-3, RHO, MU), law(eps, 1e-12, 0.3e-3, RHO, MU)
        assert math.isfinite(tiny) and tiny > 0.0
        assert tiny == pytest.approx(small, rel=1e-4)


def test_lone_grain_in_creeping_flow_is_stokes_drag():
    """eps = 1, Re -> 0: Stokes' 3 pi mu d |du| for Gidaspow (Schiller-Naumann) and Beetstra;
    Di Felice's Dallavalle Cd gives 4.8^2 / 24 = 0.96 of it, as published."""
    d = 0.2e-3
    stokes = 3.0 * math.pi * MU * d  # per unit slip
    volume = math.pi * d**3 / 6.0
    assert volume * gidaspow_exchange(1.0, 0.0, d, RHO, MU) == pytest.approx(stokes, rel=1e-12)
    assert volume * beetstra_exchange(1.0, 0.0, d, RHO, MU) == pytest.approx(stokes, rel=1e-12)
    assert volume * di_felice_exchange(1.0, 0.0, d, RHO, MU) == pytest.approx(
        0.96 * stokes, rel=1e-12)


@pytest.mark.parametrize("phi", [0.1, 0.2, 0.3])
@pytest.mark.parametrize("d", [0.1e-3, 0.3e-3, 1.0e-3])
def test_di_felice_settles_a_suspension_at_richardson_zaki(phi, d):
    """Di Felice's closure was fitted to fluidisation and sedimentation data: the steady
    settling speed of a suspension, v = eps s with zeta(eps, s) s = g (rho_s - rho_mix), is
    Richardson-Zaki's u_t eps^n within 10% for single-grain Re 0.8 to 155 (measured: -1.7 to
    -8.4%). u_t and n are the external laws (Schiller-Naumann, Richardson & Zaki 1954)."""
    eps = 1.0 - phi
    mixture = RHO + phi * (GRAIN - RHO)
    s = _bisect(lambda s: GRAVITY * (GRAIN - mixture) - di_felice_exchange(eps, s, d, RHO, MU)
                * s, 0.0, 10.0)
    u_t = terminal_velocity(d, MU, GRAIN)
    n = richardson_zaki_exponent(RHO * u_t * d / MU)
    assert eps * s == pytest.approx(u_t * eps**n, rel=0.10)


@pytest.mark.parametrize("phi", [0.4, 0.5, 0.6])
def test_beetstra_in_a_dense_bed_is_carman_kozeny(phi):
    """Beetstra's F was fitted to lattice-Boltzmann fixed beds: at Re -> 0 and phi >= 0.4 the
    bed's pressure gradient n F_total (F_total = F_d / eps) is Carman-Kozeny's
    180 mu phi^2 U / (eps^3 d^2) within 7% (its second term adds eps^4 (1 + 1.5 phi^1/2) / (10 phi):
    6.3% at phi = 0.4)."""
    eps = 1.0 - phi
    d, superficial = 0.2e-3, 1e-7
    slip = superficial / eps
    volume = math.pi * d**3 / 6.0
    drag = volume * beetstra_exchange(eps, slip, d, RHO, MU) * slip
    gradient = phi / volume * drag / eps
    carman_kozeny = 180.0 * MU * phi**2 * superficial / (eps**3 * d * d)
    assert gradient == pytest.approx(carman_kozeny, rel=0.07)
    assert gradient > carman_kozeny


def test_the_schema_offers_exactly_the_registered_closures():
    """Adding a closure: its law, its DRAG_LAWS entry and its name in the schema's Literal."""
    import typing

    choices = typing.get_args(CouplingSection.model_fields["drag"].annotation)
    assert set(choices) == set(DRAG_LAWS) == set(DRAG_CODES)
    assert len(set(DRAG_CODES.values())) == len(DRAG_CODES)
    assert drag_law("none") is no_drag and no_drag(0.5, 1.0, 1e-3, RHO, MU) == 0.0
    with pytest.raises(ValueError, match="gidaspow"):
        drag_law("stokes")


@pytest.mark.parametrize("name", ["gidaspow", "di-felice", "beetstra", "none"])
def test_the_force_loops_law_of_each_code_is_the_registered_closure(name):
    """drag_exchange, which the force loop calls with its compiled-in code, is the closure of
    DRAG_LAWS under the same name, at points on both sides of Gidaspow's switch and across Re."""
    from sphdem.coupling.drag import drag_exchange

    law = DRAG_LAWS[name]
    for eps in (0.4, 0.79, 0.81, 0.95, 1.0):
        for slip in (1e-4, 1e-2, 0.3):
            args = (eps, slip, 8.5e-4, RHO, MU)
            assert drag_exchange(DRAG_CODES[name], *args) == law(*args), (name, eps, slip)


def test_the_old_boolean_drag_still_loads():
    """Case files and checkpoints written before the closures say drag = true / false."""
    assert load_case("settling-grain", ["coupling.drag=true"]).coupling.drag == "gidaspow"
    assert load_case("settling-grain", ["coupling.drag=false"]).coupling.drag == "none"
    assert load_case("settling-grain", ["coupling.drag=\"beetstra\""]).coupling.drag == \
        "beetstra"

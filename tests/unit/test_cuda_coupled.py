"""Coupled cases on the CUDA backend, on Numba's CUDA simulator: the fluid, the grains and the
coupling run as kernels (backends/cuda_coupling.py; the paper model's bed boundary, rebuilt at
each fluid list rebuild, in backends/cuda_bed.py). A few steps of each
case must follow the CPU run within RUN_TOLERANCE of each field's largest value. The paper
model's runs agree to about 3e-15; the averaged model's scatters (eps, the reaction) add with
atomics in no fixed order, and the Tait law turns the density's rounding into pressure
differences (x 7 rho0 / (rho - rho0), about 1e3 here): after two steps they agree to about
2e-12."""
import numpy as np
import pytest

pytest.importorskip("numba.cuda", reason="numba-cuda is not installed (the [cuda] extra)")

import sphdem  # noqa: E402
from backend_comparison import TOLERANCE, watch_copies_back  # noqa: E402
from sphdem.state import BED_WALL  # noqa: E402

#: a run's fields agree within this share of their largest value (the module docstring says
#: why it is above the kernels' TOLERANCE)
RUN_TOLERANCE = 1e-10

gpu = pytest.importorskip("sphdem.backends.cuda")

STEPS = 2
#: the still-water bed shrunk to 93 grains and 126 SPH particles (its bed deposited on the CPU)
SMALL_BED = ["geometry.tank_width=0.015", "geometry.bed_height=0.005",
             "geometry.water_depth=0.012", "output.progress=false", "output.vtk=false"]


def _state(sim) -> dict:
    sim.state_on_host()
    p, g = sim.particles, sim.grains.grains
    return {"fluid pos": p.pos, "fluid vel": p.vel, "fluid rho": p.rho, "porosity": p.porosity,
            "coupling_acc": p.coupling_acc, "grain pos": g.pos, "grain vel": g.vel,
            "grain force": g.force, "external force": g.external_force}


def _runs(name, overrides):
    states = []
    for backend in ("cpu", "cuda"):
        sim = sphdem.Simulation(sphdem.load_case(name, overrides + [f"run.backend={backend}"]))
        assert sim.backend.__name__.endswith(backend)
        for _ in range(STEPS):
            sim.advance()
        states.append((sim, _state(sim)))
    return states


def _assert_follows(states, reaction=True):
    (cpu_run, cpu_state), (gpu_run, gpu_state) = states
    assert gpu_run.time == pytest.approx(cpu_run.time, rel=TOLERANCE) and cpu_run.time > 0.0
    for name, a in cpu_state.items():
        b = gpu_state[name]
        assert a.shape == b.shape, name
        scale = max(float(np.abs(a).max(initial=0.0)), 1e-300)
        err = float(np.abs(a - b).max(initial=0.0)) / scale
        assert err <= RUN_TOLERANCE, f"{name} differs by {err:.3g} of its largest value"
    # the coupling acted: the grains took a fluid force, and the water its reaction (in the
    # paper's form a grain under the bed's surface hands it to the boundary, not the water)
    assert np.abs(cpu_state["external force"]).max() > 0.0
    assert (np.abs(cpu_state["coupling_acc"]).max() > 0.0) == reaction


def test_the_settling_grain_follows_the_cpu_run():
    _assert_follows(_runs("settling-grain", ["output.progress=false", "output.vtk=false"]))


@pytest.mark.parametrize("model", ["paper", "averaged"])
def test_the_still_water_bed_follows_the_cpu_run(model):
    """The paper's form (bed boundary particles made from the resting grains, on the host at
    each rebuild) and the averaged one (eps at every SPH particle before each rates
    evaluation: the fluid kernels read what the host loop wrote)."""
    states = _runs("still-water-bed", SMALL_BED + [f"coupling.model={model}"])
    _assert_follows(states, reaction=model == "averaged")
    if model == "averaged":
        assert states[0][1]["porosity"].min() < 0.9  # the water in the pores has its eps


def _runs_with_a_rebuild_at_every_step(monkeypatch, overrides):
    """The shrunk still-water bed with no skin (a fluid list rebuild at every step) on both
    backends: one step, then STEPS steps in which the device run may not call to_host() nor
    bring an array back (host_values of an array a kernel wrote); returns the runs'
    (simulation, state) and the grains' list builds in those steps."""
    states, grain_builds = [], []
    for backend in ("cpu", "cuda"):
        sim = sphdem.Simulation(sphdem.load_case("still-water-bed", SMALL_BED + overrides + [
            "sph.skin=0", f"run.backend={backend}"]))
        sim.advance()
        copies_back = watch_copies_back(monkeypatch, gpu.MIRROR, arrays=True) if backend == "cuda" else []
        rebuilds, builds = sim.rebuilds, sim.grains.contacts.builds
        for _ in range(STEPS):
            sim.advance()
        assert sim.rebuilds == rebuilds + STEPS
        assert not copies_back
        monkeypatch.undo()
        grain_builds.append(sim.grains.contacts.builds - builds)
        states.append((sim, _state(sim)))
    return states, grain_builds


def test_the_averaged_bed_rebuilds_its_fluid_lists_on_the_device(monkeypatch):
    """With no skin the fluid's lists and the grain->fluid rows are rebuilt at every step; on
    the device those rebuilds copy nothing back while the grains keep their own list, and the
    run follows the CPU's."""
    states, grain_builds = _runs_with_a_rebuild_at_every_step(monkeypatch,
                                                              ["coupling.model=averaged"])
    assert grain_builds == [0, 0]  # the grains' list held
    _assert_follows(states)


@pytest.mark.parametrize("rule", [[], ["coupling.bed_rest_rule=slow",
                                         "coupling.bed_hold_time=0.1"]],
                         ids=["no-sliding", "slow-held"])
def test_the_paper_bed_rebuilds_its_boundary_on_the_device(monkeypatch, rule):
    """The paper model rebuilds its bed's boundary particles at every fluid list rebuild
    (coupling/coupler.regenerate_bed). With no skin that is every step; on the device those
    rebuilds run as kernels (backends/cuda_bed.py) and bring no array back (session 29's form,
    host code on host_values of the particles' arrays and four grain arrays, fails on the
    count), with both bed rules and the hold on descent, and the run follows the CPU's."""
    states, _ = _runs_with_a_rebuild_at_every_step(monkeypatch, ["coupling.model=paper"] + rule)
    _assert_follows(states, reaction=False)
    cpu_run, gpu_run = states[0][0], states[1][0]
    bed = cpu_run.particles.kind == BED_WALL
    assert bed.sum() > 0  # the bed's boundary stands
    np.testing.assert_array_equal(gpu_run.particles.kind, cpu_run.particles.kind)
    np.testing.assert_array_equal(gpu_run.particles.pid, cpu_run.particles.pid)
    np.testing.assert_array_equal(gpu_run.coupling.surface.tops, cpu_run.coupling.surface.tops)


def test_a_coupled_case_says_no_phase_runs_on_the_host():
    """summary.json's backend record names the phases run on the host (runner.py): none, now
    that the coupling has kernels."""
    from sphdem.backends import cpu, host_phases

    case = sphdem.load_case("settling-grain", ["output.progress=false"])
    assert host_phases(gpu, case) == []
    assert host_phases(cpu, case) == []


def test_the_averaged_bed_stays_on_the_device_between_list_builds(monkeypatch):
    """Issue 22: the state stays on the device between outputs. Four fluid steps of the small
    averaged bed (156 grain sub-steps, no list build on the way) bring nothing back to the host:
    the fluid, the grains, the coupling and the wall guard all run as kernels. With the coupling's
    loops on the host (session 24's form: HOST_PHASES = {"coupling"}) the same four steps
    called to_host 36 times."""
    sim = sphdem.Simulation(sphdem.load_case("still-water-bed", SMALL_BED + [
        "coupling.model=averaged", "run.backend=cuda"]))
    for _ in range(2):
        sim.advance()
    copies_back = watch_copies_back(monkeypatch, gpu.MIRROR)
    builds = (sim.grains.contacts.builds, sim.rebuilds)
    for _ in range(4):
        sim.advance()
    assert (sim.grains.contacts.builds, sim.rebuilds) == builds  # no list build
    assert sim.coupling.substeps > 10
    assert len(copies_back) == 0


@pytest.mark.long  # 5.4 min on the simulator (2 fluid steps of 1,956 particles, 4,243 grains)
def test_the_coarse_wall_jet_keeps_its_state_on_the_device(monkeypatch):
    """Issue 22: the state stays on the device between outputs, in the paper's flume. The
    coarse wall jet in the paper model with no skin (a fluid list rebuild, so a bed rebuild, at
    every step) and its drains and outflow face: after the set-up's step, a step calls no
    to_host() and brings no array back (before session 30 the drains' outflow check called
    to_host at every step, and the bed's rebuild brought the particles back)."""
    sim = sphdem.Simulation(sphdem.load_case("wall-jet", [
        "case.preset=coarse", "sph.skin=0", "output.progress=false", "output.vtk=false",
        "run.backend=cuda"]))
    sim.advance()
    assert sim.scene.drains and sim.coupling.bed_lattice is not None
    copies_back = watch_copies_back(monkeypatch, gpu.MIRROR, arrays=True)
    rebuilds = sim.rebuilds
    sim.advance()
    assert sim.rebuilds == rebuilds + 1
    assert copies_back == []

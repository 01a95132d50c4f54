"""The CUDA backend's coupling kernels against the CPU backend's loops, on Numba's CUDA simulator
(on a GPU machine, NUMBA_ENABLE_CUDASIM=0 runs the same tests on the device).

A small still-water bed (93 grains, 126 SPH particles, 2D) takes two coupled steps on the CPU,
in the averaged model (eps at every SPH particle, the drag at the water's eps and the water's
viscosity) and in the paper's (the bed boundary, sheltering, Eq. 30's grain sums, the drag at
the suspension's viscosity), with Eq. 34 on so that every sum of the fields is taken. Then each
coupling name of the interface takes copies of that state on both backends and must give the
same arrays within 1e-12 of each field's largest value. The scatters onto the fluid add with
atomics on the device, in no fixed order, so they agree to rounding, not bit for bit."""
from collections import namedtuple

import numpy as np
import pytest

pytest.importorskip("numba.cuda", reason="numba-cuda is not installed (the [cuda] extra)")

import sphdem  # noqa: E402
from backend_comparison import TOLERANCE, assert_close, copy_bundle  # noqa: E402
from sphdem.backends import cpu  # noqa: E402
from sphdem.coupling.bed import NO_SURFACE  # noqa: E402
from sphdem.coupling.coupler import MOBILISATION_RULES  # noqa: E402
from sphdem.sph.kernels import SUPPORT  # noqa: E402

gpu = pytest.importorskip("sphdem.backends.cuda")

SMALL_BED = ["geometry.tank_width=0.015", "geometry.bed_height=0.005",
             "geometry.water_depth=0.012", "output.progress=false", "output.vtk=false",
             "coupling.viscous_term=true"]


@pytest.fixture(scope="module", params=["averaged", "paper"])
def coupled(request):
    sim = sphdem.Simulation(sphdem.load_case("still-water-bed", SMALL_BED + [
        f"coupling.model={request.param}"]))
    for _ in range(2):
        sim.advance()
    assert len(sim.coupling.active) > 0
    return sim


def _inputs(sim):
    """Fresh copies of every bundle a coupling loop reads or writes."""
    c = sim.coupling
    p = sim.particles
    g = sim.grains.grains
    n = len(p)
    return {"fluid": copy_bundle(p.arrays()), "fields": copy_bundle(c.fields()),
            "forces": copy_bundle(c.forces()), "grains": copy_bundle(g.arrays()),
            "vector": np.zeros((n, 3)), "first": np.zeros(n), "second": np.zeros(n),
            "marks": np.ones(len(g), dtype=bool), "per_grain": np.zeros(len(g))}


#: what a sentinel-filled output holds before a call (a kernel that wrote nothing keeps it)
SENTINEL = -123.0


def _run(name, module, sim, st):
    """Runs interface name `name` of `module` on the copies `st`: returns the arrays it writes
    (as a named tuple) and the value it returned. Those arrays are filled with SENTINEL
    first."""
    c = sim.coupling
    fluid, fields, forces, grains = st["fluid"], st["fields"], st["forces"], st["grains"]
    fluid_pairs, grain_pairs = sim.nbr.pairs(), c.table.pairs()
    box, prm, cprm = sim.box, sim.sph_params, c.params
    system = sim.grains
    volume = np.linspace(0.0, 1e-10, len(st["first"]))
    surface = c.surface.grid() if c.surface is not None else NO_SURFACE  # the paper model's
    grid, order, cell_start = cpu.cell_sort(grains.pos, SUPPORT * sim.h, system.domain_lo,
                                            system.domain_hi, system.periodic, c.dim)
    needed = np.arange(len(grains.pos)) % 3 != 0  # a grain not needed gets 0
    calls = {
        "fluid_velocity_laplacian": ({"laplacian": st["vector"]}, lambda: (
            module.fluid_velocity_laplacian(fluid, fluid_pairs, box, prm, st["vector"]))),
        "grain_fluid_fields": (fields._asdict(), lambda: module.grain_fluid_fields(
            c.active, grains.pos, fluid, c.fluid_laplacian, grain_pairs, box, prm, cprm,
            fields, c.fit_scratch)),
        "grain_fluid_forces": (forces._asdict(), lambda: module.grain_fluid_forces(
            c.active, grains, c.volume, fields, c.grain_sum, cprm, forces)),
        "spread_reaction": ({"reaction": st["vector"]}, lambda: module.spread_reaction(
            c.active, c.force, c.volume, c.exposed, fluid, grain_pairs, fields, prm, cprm,
            st["vector"])),
        "fluid_porosity": ({"porosity": fluid.porosity}, lambda: module.fluid_porosity(
            c.active, grains.pos, c.volume_fs, fluid, grain_pairs, fluid_pairs, box, prm,
            cprm)),
        "grain_volume_near_fluid": ({"all": st["first"], "mobilised": st["second"]},
                                    lambda: module.grain_volume_near_fluid(
            c.active, c.volume_fs, c.exposed, grain_pairs, fields, st["first"],
            st["second"])),
        "suspended_fraction_field": ({"alpha": st["first"]},
                                     lambda: module.suspended_fraction_field(
            fluid, fluid_pairs, box, prm, 2.0 * volume, volume, st["first"])),
        "mobilised_grains": ({"mobilised": st["marks"]}, lambda: module.mobilised_grains(
            c.exposed, grains.kind, system.contact_count, system.sliding_count, grains.vel,
            MOBILISATION_RULES["moving"], 1e-4, st["marks"])),
        "exposed_grains": ({"exposed": st["marks"]}, lambda: module.exposed_grains(
            c.active, c.fluid_neighbours, st["marks"])),
        "returning_grains": ({"returns": st["marks"]}, lambda: module.returning_grains(
            c.active, c.exposed, grains.kind, grains.pos, surface, st["marks"])),
        "shift_external_force": ({"force": grains.force}, lambda: module.shift_external_force(
            grains.force, grains.external_force, c.force)),
        "set_rows": ({"external_force": grains.external_force}, lambda: module.set_rows(
            grains.external_force, c.force)),
        "grain_solid_sums": ({"grain_sum": st["per_grain"]}, lambda: module.grain_solid_sums(
            grains.pos, c.volume_fs, needed, grid.sorted_cells(order, cell_start), prm,
            st["per_grain"])),
        "grains_at_rest": ({"at_rest": st["marks"]}, lambda: module.grains_at_rest(
            grains.kind, system.contact_count, system.sliding_count, st["marks"])),
        "lattice_grain_sums": ({"grain_sum": st["per_grain"]},
                               lambda: module.lattice_grain_sums(
            grains.pos, c.volume_fs, needed, sim.h / 8, prm, system.domain(), st["per_grain"])),
    }
    written, call = calls[name]
    if name != "shift_external_force":  # that one adds to what it writes
        for values in written.values():
            values[...] = True if values.dtype == bool else SENTINEL
    returned = call()
    module.to_host()
    return namedtuple("Written", list(written))(*written.values()), returned


@pytest.mark.parametrize("name", [name for name in gpu.COUPLING_KERNEL_NAMES
                                  if name != "grains_near_fluid"])  # test_cuda_sort.py's
def test_each_coupling_kernel_matches_the_cpu_loop(coupled, name):
    a, returned_cpu = _run(name, cpu, coupled, _inputs(coupled))
    b, returned_gpu = _run(name, gpu, coupled, _inputs(coupled))
    # the loop wrote something that a kernel which did nothing would not have
    assert any(not np.array_equal(x, x.dtype.type(True) if x.dtype == bool else SENTINEL)
               for x in a) or name == "shift_external_force"
    assert_close(a, b, name)
    if returned_cpu is not None:
        assert np.isfinite(returned_cpu)
        assert returned_gpu == pytest.approx(returned_cpu, rel=TOLERANCE)


def test_the_coupling_loops_on_the_device_are_the_whole_coupling():
    """Every coupling name of the interface runs a kernel here (the paper model's bed boundary,
    host code, brings back what it reads: test_cuda_coupled.py); none runs
    through the phase-wide host view any more."""
    coupling_names = {"fluid_velocity_laplacian", "grain_fluid_fields", "grain_fluid_forces",
                      "spread_reaction", "fluid_porosity", "grain_volume_near_fluid",
                      "suspended_fraction_field", "mobilised_grains", "exposed_grains",
                      "returning_grains", "grains_near_fluid", "grain_solid_sums",
                      "lattice_grain_sums", "grains_at_rest"}
    assert coupling_names <= set(cpu.__all__)
    on_host = coupling_names - set(gpu.COUPLING_KERNEL_NAMES)
    assert on_host == set()
    assert gpu.HOST_NAMES == ["viscous_parts"]  # a gauge, at outputs
    assert "coupling" not in gpu.HOST_PHASES

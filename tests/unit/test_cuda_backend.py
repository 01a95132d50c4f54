"""The CUDA backend against the CPU backend, on Numba's CUDA simulator (no GPU needed; on a GPU
machine, NUMBA_ENABLE_CUDASIM=0 runs the same tests on the device). Each kernel takes copies of
one state and must give the CPU loop's arrays within 1e-12 of each field's largest value, and a
short run must follow the CPU run's. tests/gpu/compile_for_device.py compiles every kernel for
sm_90, which the simulator does not. tests/conftest.py turns the simulator on."""
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("numba.cuda", reason="numba-cuda is not installed (the [cuda] extra)")

import sphdem  # noqa: E402
from backend_comparison import (TOLERANCE, assert_close, assert_series_close,  # noqa: E402
                                copy_bundle, watch_copies_back)
from sphdem.backends import cpu, device  # noqa: E402
from sphdem.errors import CaseError  # noqa: E402

gpu = pytest.importorskip("sphdem.backends.cuda")

# a coarse dam break (482 particles) with the stress-tensor operator, so that the viscous pass
# runs, and density diffusion on (the case's default)
CASE = ["sph.dx=0.1", "sph.viscous_operator=stress", "output.progress=false", "output.vtk=false"]


@pytest.fixture(scope="module")
def state():
    sim = sphdem.Simulation(sphdem.load_case("dam-break", CASE))
    for _ in range(2):
        sim.advance()
    assert sim.needs_viscosity_pass
    return sim


def _calls(sim):
    """name -> (arguments, which of them the call writes): the fluid's interface."""
    p, pairs, prm = sim.particles, sim.nbr.pairs(), sim.sph_params
    fluid, level = p.arrays(), p.saved_level()
    return {
        "fluid_pressure": ((fluid, prm), (0,)),
        "wall_state": ((fluid, pairs, sim.box, sim.wall_acc, prm), (0,)),
        "strain_rate_and_viscosity": ((fluid, pairs, sim.box, prm, sim.rheology_params), (0,)),
        "fluid_rates": ((fluid, pairs, sim.box, prm), (0,)),
        "integrate_fluid": ((fluid, level, 2e-4, False, sim.domain_lo, sim.box), (0, 1)),
        "symplectic_predict": ((fluid, level, 2e-4, sim.domain_lo, sim.box), (0, 1)),
        "symplectic_correct": ((fluid, level, 2e-4, sim.domain_lo, sim.box), (0, 1)),
    }


@pytest.mark.parametrize("name", ["fluid_pressure", "wall_state", "strain_rate_and_viscosity",
                                  "fluid_rates", "integrate_fluid", "symplectic_predict",
                                  "symplectic_correct"])
def test_each_kernel_matches_the_cpu_loop(state, name):
    args, written = _calls(state)[name]
    sides = []
    for module in (cpu, gpu):
        copied = tuple(copy_bundle(a) if i in written else a for i, a in enumerate(args))
        getattr(module, name)(*copied)
        module.to_host()  # the CUDA backend keeps what it wrote on the device until asked
        sides.append(copied)
    for i in written:
        assert_close(sides[0][i], sides[1][i], name)
    # the call changed something: a kernel that wrote nothing would pass the comparison
    assert any(not np.array_equal(x, y) for i in written
               for x, y in zip(args[i], sides[1][i]) if isinstance(x, np.ndarray))


def test_extrema_and_neighbour_table_match_the_cpu(state):
    p = state.particles
    a = cpu.fluid_extrema(p.acc, p.vel, p.viscosity, p.rho, p.kind)
    b = gpu.fluid_extrema(p.acc, p.vel, p.viscosity, p.rho, p.kind)
    np.testing.assert_allclose(b, a, rtol=TOLERANCE)
    assert min(a) > 0.0
    grid, order, cell_start = cpu.cell_sort(p.pos, state.cutoff, state.domain_lo,
                                            state.domain_hi, state.periodic, state.dim)
    cells = grid.sorted_cells(order, cell_start)
    tables = []
    for module in (cpu, gpu):
        pairs = state.nbr.pairs()._replace(table=np.full_like(state.nbr.table, -1),
                                           counts=np.zeros_like(state.nbr.counts))
        largest = module.fill_neighbor_table(p.pos, p.pos, cells, state.cutoff, True, pairs)
        module.to_host()
        tables.append((largest, pairs))
    assert tables[0][0] == tables[1][0] > 0
    np.testing.assert_array_equal(tables[0][1].counts, tables[1][1].counts)
    np.testing.assert_array_equal(tables[0][1].table, tables[1][1].table)


@pytest.mark.parametrize("scheme", ["symplectic", "verlet"])
def test_a_short_run_follows_the_cpu_run(scheme):
    runs = []
    for backend in ("cpu", "cuda"):
        sim = sphdem.Simulation(sphdem.load_case(
            "dam-break", CASE + [f"time.scheme={scheme}", f"run.backend={backend}"]))
        assert sim.backend.__name__.endswith(backend)
        for _ in range(3):
            sim.advance()
        runs.append(sim)
    cpu_run, gpu_run = runs
    gpu_run.state_on_host()
    assert gpu_run.time == pytest.approx(cpu_run.time, rel=TOLERANCE)
    assert_close(cpu_run.particles.arrays(), gpu_run.particles.arrays(), scheme)
    assert np.abs(cpu_run.particles.vel).max() > 0.0  # the water moved


def test_the_checks_and_a_moving_body_match_the_cpu(state):
    p = state.particles
    bounds = []
    for module in (cpu, gpu):
        lo, hi = np.empty(3), np.empty(3)
        module.fluid_bounds(p.pos, p.kind, lo, hi)
        bounds.append((lo, hi))
    fluid = p.pos[p.kind == 0]
    for lo, hi in bounds:  # against NumPy's
        np.testing.assert_array_equal(lo, fluid.min(axis=0))
        np.testing.assert_array_equal(hi, fluid.max(axis=0))
    acc = p.acc.copy()
    assert cpu.first_non_finite(acc, p.vel) == gpu.first_non_finite(acc, p.vel) == -1
    gpu.to_host()  # host code that changes an array asks for the state first (to_host)
    rows = np.flatnonzero(p.kind == 0)[[9, 4]]  # two fluid particles
    acc[rows, 1] = np.nan
    assert cpu.first_non_finite(acc, p.vel) == gpu.first_non_finite(acc, p.vel) == rows.min()
    for module in (cpu, gpu):  # a max passes a NaN over: both count the non-finite apart
        assert np.isnan(module.fluid_extrema(acc, p.vel, p.viscosity, p.rho, p.kind)[0])
    moved = []
    body = np.where(p.kind != 0, 0, -1).astype(np.int16)  # every boundary particle: body 0
    for module in (cpu, gpu):
        pos, vel = p.pos.copy(), p.vel.copy()
        module.move_body(pos, vel, p.pos_ref, body, 0, np.array([0.0, 0.0, 0.25]),
                         np.array([0.0, 0.0, 5.0]))
        module.to_host()
        moved.append((pos, vel))
    np.testing.assert_array_equal(moved[0][0], moved[1][0])
    np.testing.assert_array_equal(moved[0][1], moved[1][1])
    wall = body == 0
    np.testing.assert_array_equal(moved[1][0][wall], p.pos_ref[wall] + [0.0, 0.0, 0.25])
    np.testing.assert_array_equal(moved[1][0][~wall], p.pos[~wall])


GATED = ["geometry.column_width=0.1", "geometry.column_height=0.1", "geometry.tank_length=0.3",
         "geometry.gate=true", "geometry.gate_lift_height=0.1", "geometry.gate_lift_duration=0.05",
         "sph.dx=0.02", "time.max_steps=12", "time.output_interval=0.001",
         "time.checkpoint_interval=0.002", "output.progress=false"]


def test_a_run_with_a_gate_outputs_and_checkpoints_matches_the_cpu_run(tmp_path):
    """The state lives on the device between steps: the gate's motion, the re-sorts, the
    outputs (series.csv, VTK) and the checkpoints must see what the kernels computed."""
    from sphdem.io.checkpoint import latest_valid_checkpoint, read_checkpoint
    from sphdem.io.series import read_series_columns

    results = []
    for backend in ("cpu", "cuda"):
        out = tmp_path / backend
        summary = sphdem.run_case(sphdem.load_case("dam-break", GATED + [
            f"run.backend={backend}"]), out)
        arrays, scalars, _ = read_checkpoint(latest_valid_checkpoint(out / "checkpoints"))
        results.append((summary, read_series_columns(out / "series.csv"), arrays["sph"]))
    (s_cpu, rows_cpu, sph_cpu), (s_gpu, rows_gpu, sph_gpu) = results
    assert s_cpu["steps"] == s_gpu["steps"] == 12
    assert_series_close(rows_cpu, rows_gpu)
    for name in ("pos", "vel", "rho", "pid"):
        np.testing.assert_allclose(sph_gpu[name], sph_cpu[name], rtol=TOLERANCE, atol=1e-15,
                                   err_msg=name)
    gate = sph_cpu["kind"] == 2
    assert gate.any() and np.abs(sph_gpu["vel"][gate, 2]).max() > 0.0  # the gate was lifting


def test_a_phase_the_backend_lacks_is_refused_by_name(monkeypatch):
    monkeypatch.setattr(gpu, "PHASES", frozenset({"fluid"}))
    with pytest.raises(CaseError, match="run.backend = 'cuda' does not run the coupling and "
                                        "grains of this case yet"):
        sphdem.Simulation(sphdem.load_case("settling-grain", ["run.backend=cuda",
                                                              "output.progress=false"]))


def test_no_gpu_says_what_to_do(monkeypatch):
    monkeypatch.setattr(device, "simulated", lambda: False)
    with pytest.raises(CaseError, match="NUMBA_ENABLE_CUDASIM=1.*simulator"):
        device.require_gpu(SimpleNamespace(is_available=lambda: False))
    device.require_gpu(SimpleNamespace(is_available=lambda: True))


def _has_nvvm() -> bool:
    probe = "from cuda.pathfinder import load_nvidia_dynamic_lib as f; f('nvvm')"
    return subprocess.run([sys.executable, "-c", probe], capture_output=True).returncode == 0


@pytest.mark.skipif(not _has_nvvm(), reason="NVVM is not installed (the [cuda] extra)")
def test_every_kernel_compiles_for_the_h100():
    script = Path(__file__).parents[1] / "gpu" / "compile_for_device.py"
    env = dict(os.environ, NUMBA_ENABLE_CUDASIM="0")
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env,
                          timeout=1200)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert "99 kernels, 0 failed" in done.stdout


def test_the_kernels_take_the_interface_arguments():
    """The CUDA backend implements every name of the CPU backend's interface (a kernel, or the
    CPU loop on the host: HOST_NAMES), each called with the same parameters."""
    import inspect

    assert sorted(gpu.__all__) == sorted(cpu.__all__)
    for name in gpu.__all__:
        theirs = getattr(cpu, name)
        theirs = getattr(theirs, "py_func", theirs)
        if hasattr(theirs, "make"):  # compiled.PerChoice: the signature is in the docs
            continue
        assert list(inspect.signature(getattr(gpu, name)).parameters) == \
            list(inspect.signature(theirs).parameters), name


def test_the_outflow_check_matches_the_cpu_and_numpy(state):
    """sph/checks.particle_leaving on both backends against NumPy's masks (the form of
    Simulation.remove_outflow before session 30): water in a drain's box is drained, other
    water beyond the outflow face x+ leaves, beyond a closed face escapes."""
    from sphdem.sph.checks import (DRAINED, ESCAPED, FACE_CLOSED, FACE_OUTFLOW, OUTFLOW,
                                   STAYS, OutflowCheck)

    p = state.particles
    pos = p.pos.copy()
    fluid = np.flatnonzero(p.kind == 0)
    lo, hi = state.domain_lo, state.domain_hi
    pos[fluid[:5], 0] = hi[0] + 0.01  # beyond x+, the outflow face
    pos[fluid[5:8], 2] = lo[2] - 0.01  # beyond z-, closed
    pos[fluid[8], [0, 2]] = hi[0] + 0.01, lo[2] - 0.01  # beyond both: x first, it leaves
    corner = pos[fluid[20]]  # a drain's box round three fluid particles' worth of water
    drain_lo, drain_hi = (corner - 0.15)[None, :], (corner + 0.15)[None, :]
    faces = np.full((3, 2), FACE_CLOSED, dtype=np.int8)
    faces[1] = 0  # y in 2D: not checked
    faces[0, 1] = FACE_OUTFLOW
    check = OutflowCheck(drain_lo, drain_hi, faces, lo, hi)
    results = []
    for module in (cpu, gpu):
        codes = module.empty(len(p), np.int8)
        counts = module.mark_leaving(pos, p.kind, check, codes)
        masses = [module.leaving_mass(codes, p.mass, code) for code in (DRAINED, OUTFLOW)]
        module.to_host()
        results.append((counts, codes.copy(), masses))
    is_fluid = p.kind == 0
    drained = is_fluid & np.all((pos >= drain_lo[0]) & (pos <= drain_hi[0]), axis=1)
    leaves = is_fluid & ~drained & (pos[:, 0] > hi[0])
    escaped = is_fluid & ~drained & ~leaves & ((pos[:, 2] < lo[2]) | (pos[:, 2] > hi[2])
                                              | (pos[:, 0] < lo[0]))
    expected = np.select([drained, leaves, escaped], [DRAINED, OUTFLOW, ESCAPED], STAYS)
    for counts, codes, masses in results:
        np.testing.assert_array_equal(codes, expected)
        assert counts == tuple(int((expected == c).sum()) for c in range(4))
        assert masses[0] == pytest.approx(p.mass[drained].sum(), rel=TOLERANCE)
        assert masses[1] == pytest.approx(p.mass[leaves].sum(), rel=TOLERANCE)
    assert results[0][0][DRAINED] > 0 and results[0][0][OUTFLOW] == 6
    assert results[0][0][ESCAPED] == 3


def test_a_run_with_drains_keeps_its_state_on_the_device(monkeypatch):
    """A flume's drains made the outflow check bring the whole state back at every step
    (to_host, before session 30). The dam break with a drain box over part of its water: on
    the device the steps, the drained water's removal and its count call no to_host, and the
    run drains what the CPU run drains."""
    runs = []
    for backend in ("cpu", "cuda"):
        sim = sphdem.Simulation(sphdem.load_case("dam-break", CASE + [f"run.backend={backend}"]))
        water = sim.particles.pos[sim.particles.kind == 0]
        sim.scene.drains = [(water.min(axis=0) - 1.0, water.min(axis=0) + 0.15)]
        sim.outflow_check = sim._outflow_check()
        copies_back = (watch_copies_back(monkeypatch, gpu.MIRROR) if backend == "cuda"
                       else [])
        for _ in range(3):
            sim.advance()
        assert not copies_back
        monkeypatch.undo()
        sim.state_on_host()
        runs.append(sim)
    cpu_run, gpu_run = runs
    assert cpu_run.drained_count == gpu_run.drained_count > 0
    assert gpu_run.drained_mass == pytest.approx(cpu_run.drained_mass, rel=TOLERANCE)
    assert_close(cpu_run.particles.arrays(), gpu_run.particles.arrays(), "drained run")

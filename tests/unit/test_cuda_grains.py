"""The CUDA backend's grains against the CPU backend, on Numba's CUDA simulator (on a GPU
machine, NUMBA_ENABLE_CUDASIM=0 runs the same tests on the device).

A small pack of grains (overlapping, moving and spinning, two of them fixed, periodic along x,
with a floor, a side wall and a finite gate-like wall) is stepped a few sub-steps on the CPU,
so that springs hold values; then each grain kernel takes copies of that state and must give
the CPU loop's arrays within 1e-12 of each field's largest value. The contact kernel adds a
pair's share to its partner with atomics, in no fixed order, so the forces agree to rounding,
not bit for bit. A short run with Verlet-list builds and wall markings on the way must follow
the CPU run, and the options whose loops are not on the device yet are refused by key."""
import numpy as np
import pytest

pytest.importorskip("numba.cuda", reason="numba-cuda is not installed (the [cuda] extra)")

import sphdem  # noqa: E402
from backend_comparison import (TOLERANCE, assert_close, assert_series_close,  # noqa: E402
                                copy_bundle, watch_copies_back)
from sphdem.backends import cpu  # noqa: E402
from sphdem.case.grain_builders import grain_system  # noqa: E402
from sphdem.dem.contact import hertz_mindlin, linear_spring_dashpot  # noqa: E402
from sphdem.dem.drivers import EVERY_PAIR  # noqa: E402
from sphdem.dem.params import FINE, PairSelection  # noqa: E402
from sphdem.dem.sleep import CheckArrays, SleepArrays, SleepParams  # noqa: E402
from sphdem.dem.walls import PlaneWalls  # noqa: E402
from sphdem.errors import CaseError  # noqa: E402
from sphdem.state import FIXED_GRAIN, Grains  # noqa: E402

gpu = pytest.importorskip("sphdem.backends.cuda")

DIAMETER = 1e-3
#: a lattice of grains closer than a diameter: every neighbour pair overlaps at first
SPACING = 0.93 * DIAMETER
LATTICE = {2: (8, 1, 4), 3: (6, 3, 3)}


def _case(dim, law, extra=()):
    return sphdem.load_case("grain-impact", [
        f"case.dim={dim}", f"grains.diameter={DIAMETER}", f"dem.contact={law}",
        "dem.rolling_friction=0.05", "dem.substepping=single", "output.progress=false",
        *extra])


def _pack(dim, law, backend="cpu", seed=3, fine=False, extra=()):
    """A GrainSystem of the lattice (module docstring) on `backend`, before any step; `fine`:
    every third grain is 15% smaller, and the grains below 0.95 d are stepped as the fine class."""
    nx, ny, nz = LATTICE[dim]
    rng = np.random.default_rng(seed)
    ys = [0.0] if dim == 2 else [(j + 0.5) * SPACING for j in range(ny)]
    pos = np.array([[(i + 0.5) * SPACING, y, (k + 0.5) * SPACING]
                    for i in range(nx) for y in ys for k in range(nz)])
    n = len(pos)
    radius = 0.5 * DIAMETER * rng.uniform(0.9, 1.1, n)
    if fine:
        radius[::3] *= 0.85
    vel = rng.normal(0.0, 0.02, (n, 3))
    omega = rng.normal(0.0, 20.0, (n, 3))
    if dim == 2:
        vel[:, 1] = 0.0
        omega[:, [0, 2]] = 0.0
    kind = np.zeros(n, dtype=np.int8)
    kind[[1, 5]] = FIXED_GRAIN  # a fixed pair of neighbours too: their contact is skipped
    vel[kind == FIXED_GRAIN] = omega[kind == FIXED_GRAIN] = 0.0
    grains = Grains.spheres(pos, radius, 2650.0, kind=kind, vel=vel, omega=omega)
    length = nx * SPACING
    depth = ny * SPACING if dim == 3 else 0.0
    walls = PlaneWalls()
    walls.add("floor", (0, 0, 0), (0, 0, 1))
    if dim == 3:
        walls.add("y-", (0, 0, 0), (0, 1, 0))
    # a wall with a box (its edge is in reach of the top grains): the gate's and the pit's form
    walls.add("gate", (0.5 * length, 0, 0), (-1, 0, 0), lo=(-1, -1, 0.0),
              hi=(1, 1, 1.6 * SPACING))
    stepping = ["dem.substepping=by-size", f"dem.fine_diameter={0.95 * DIAMETER}"] if fine \
        else []
    case = _case(dim, "hertz-mindlin" if law is hertz_mindlin else "linear",
                 [f"run.backend={backend}", *stepping, *extra])
    system = grain_system(case, grains, walls, (0.0, 0.0, 0.0),
                          (length, depth, (nz + 2) * SPACING), periodic=[True, False, False])
    return system


@pytest.fixture(scope="module", params=[(3, linear_spring_dashpot), (2, linear_spring_dashpot),
                                        (3, hertz_mindlin)],
                ids=["3d-linear", "2d-linear", "3d-hertz"])
def stepped(request):
    dim, law = request.param
    system = _pack(dim, law)
    system.run(8)
    assert system.contact_count.sum() > 0 and system.wall_contacts.near.any()
    return system


def _live(rows):
    """ContactRows with the entries past each row's count zeroed (the list's buffers hold
    whatever np.empty gave there, which no loop reads)."""
    past = np.arange(rows.table.shape[1])[None, :] >= rows.counts[:, None]
    table, shear, active = rows.table.copy(), rows.shear.copy(), rows.active.copy()
    table[past] = 0
    shear[past] = 0.0
    active[past] = 0
    return rows._replace(table=table, shear=shear, active=active)


def _compare(a, b, label):
    if hasattr(a, "counts") and hasattr(a, "shear"):  # ContactRows
        a, b = _live(a), _live(b)
    assert_close(a, b, label)


def _calls(system, selection):
    """name -> (arguments, which of them the call writes): the grains' kernel names."""
    arrays, tallies, rows = system.bundle(), system.tallies(), system.contacts.rows()
    prm, dt = system.params, system.dt
    wall_rows = system.wall_contacts.rows()
    return {
        "grain_body_forces": ((arrays, prm, tallies), (0, 2)),
        "grain_clear_forces": ((arrays, tallies), (0, 1)),
        "add_grain_contacts": ((arrays, system.contacts.slabs, rows, system.box, dt, prm,
                                system.contact_law, tallies, selection), (0, 2, 7)),
        "wall_contact_forces": ((arrays, system.walls.arrays(), wall_rows,
                                 system.last_contact_duration, dt, prm, system.contact_law,
                                 tallies, selection), (0, 2, 3, 7)),
        "grain_first_half": ((arrays, 0.5 * dt, dt, prm, system.domain_lo, system.box), (0,)),
        "grain_second_half": ((arrays, dt, prm), (0,)),
    }


def _both(name, args, written):
    """Runs `name` on the CPU and on the CUDA backend, each on its own copies of `written`;
    returns (cpu result, cuda result, cpu arguments, cuda arguments)."""
    sides, results = [], []
    for module in (cpu, gpu):
        copied = tuple((copy_bundle(a) if isinstance(a, tuple) else np.array(a, copy=True))
                       if i in written else a for i, a in enumerate(args))
        results.append(getattr(module, name)(*copied))
        module.to_host()  # the CUDA backend keeps what it wrote on the device until asked
        sides.append(copied)
    return results[0], results[1], sides[0], sides[1]


@pytest.mark.parametrize("name", ["grain_body_forces", "grain_clear_forces",
                                  "add_grain_contacts", "wall_contact_forces",
                                  "grain_first_half", "grain_second_half"])
def test_each_grain_kernel_matches_the_cpu_loop(stepped, name):
    args, written = _calls(stepped, EVERY_PAIR)[name]
    result_cpu, result_gpu, side_cpu, side_gpu = _both(name, args, written)
    for i in written:
        if isinstance(args[i], tuple):
            _compare(side_cpu[i], side_gpu[i], name)
        else:
            np.testing.assert_allclose(side_gpu[i], side_cpu[i], rtol=0.0,
                                       atol=TOLERANCE * np.abs(side_cpu[i]).max(), err_msg=name)
    if result_cpu is not None:  # the largest speed
        assert result_gpu == pytest.approx(result_cpu, rel=TOLERANCE) and result_cpu > 0.0
    # the call changed something: a kernel that wrote nothing would pass the comparison
    assert any(not np.array_equal(x, y) for i in written
               for x, y in zip(args[i] if isinstance(args[i], tuple) else (args[i],),
                               side_gpu[i] if isinstance(args[i], tuple) else (side_gpu[i],))
               if isinstance(x, np.ndarray))


def test_contacts_of_one_class_and_part_of_the_list_match_the_cpu(stepped):
    """A pass over the fine pairs only, through the rows of the fine grains (substeps.BySize's
    fast pass): the selection and the slab rows on the device."""
    system = stepped
    step_class = (np.arange(len(system.grains)) % 3 == 0).astype(np.int8)
    rows = system.contacts.rows()
    part = cpu.slab_rows(system.contacts.slabs, rows.table, rows.counts,
                         (step_class == FINE).view(np.uint8))
    assert 0 < len(part.grains) < len(system.grains)
    args, written = _calls(system, PairSelection(step_class, FINE))["add_grain_contacts"]
    args = args[:1] + (part,) + args[2:]
    _, _, side_cpu, side_gpu = _both("add_grain_contacts", args, written)
    for i in written:
        _compare(side_cpu[i], side_gpu[i], "fine pass")
    touched = side_cpu[7].contacts > 0
    assert touched.any() and not touched.all()  # some pairs taken, others left out


@pytest.mark.parametrize("every", [1, 4, 100])
def test_the_rows_of_a_partial_pass_match_the_cpu_and_an_oracle(stepped, every):
    """slab_rows on the device (flags, scan, compaction): the rows that hold a marked grain
    (every `every`-th; 100: one grain) in the list's order, and each slab's start in them,
    equal the CPU's exactly, and both equal the rows picked one by one in Python."""
    rows = stepped.contacts.rows()
    slabs = stepped.contacts.slabs
    marked = (np.arange(len(stepped.grains)) % every == 0).astype(np.uint8)
    cpu_rows = cpu.slab_rows(slabs, rows.table, rows.counts, marked)
    gpu_rows = gpu.slab_rows(slabs, rows.table, rows.counts, marked)
    gpu.to_host()
    oracle, starts = [], []
    for slab in range(len(slabs.start) - 1):
        starts.append(len(oracle))
        for i in slabs.grains[slabs.start[slab]:slabs.start[slab + 1]]:
            if marked[i] or marked[rows.table[i, :rows.counts[i]]].any():
                oracle.append(i)
    starts.append(len(oracle))
    assert 0 < len(oracle) and (len(oracle) < len(stepped.grains)) == (every > 1)
    for found in (cpu_rows, gpu_rows):
        np.testing.assert_array_equal(found.grains, oracle)
        np.testing.assert_array_equal(found.start, starts)


def _sleep_state(system, rng):
    """SleepParams, a SleepArrays of the stepped pack and a copy of its grains' bundle in which
    every branch of a check is taken: a tenth of the grains fast, the others slow and their net
    forces about the threshold, a third of
    the free grains asleep, rest times about the sleep time, reference loads from a third to
    three times the contacts' load, small fluid forces."""
    n = len(system.grains)
    g = copy_bundle(system.grains.arrays())
    weight = g.mass * 9.81
    moving = rng.random(n) < 0.1  # the others slow and nearly balanced
    g.vel[:] = rng.normal(0.0, 0.003, (n, 3)) * np.where(moving, 30.0, 1.0)[:, None]
    g.omega[:] = rng.normal(0.0, 2.0, (n, 3))
    g.force[:] = rng.normal(0.0, 0.15, (n, 3)) * weight[:, None]
    g.external_force[:] = rng.normal(0.0, 1e-6, (n, 3))
    loads = CheckArrays(np.ones(n, dtype=np.uint8), np.zeros(n), np.zeros(n, dtype=np.uint8))
    cpu.add_contact_loads(system.contacts.slabs, g, system.contacts.rows(), system.box,
                          system.params, system.contact_law, loads)
    sleep = SleepArrays(
        asleep=((rng.random(n) < 0.35) & (g.kind != FIXED_GRAIN)).astype(np.uint8),
        rest_time=rng.uniform(0.0, 2e-4, n),
        load_reference=loads.load * rng.uniform(0.3, 3.0, n) + weight,
        external_reference=rng.normal(0.0, 1e-6, (n, 3)),
        frozen_contacts=rng.integers(0, 6, n).astype(np.int32),
        frozen_sliding=rng.integers(0, 3, n).astype(np.int32), frozen_energy=rng.random(n))
    return SleepParams(sleep_speed=0.02, wake_speed=0.05, sleep_time=1e-4,
                       wake_force_change=0.5, weight_per_mass=9.81), sleep, g


def test_each_sleep_kernel_matches_the_cpu_loop(stepped):
    """One check of the sleepers (backends/cuda_sleep.py) on the stepped pack, a moving wall
    on and off, and the marked wakes: each kernel's outputs against the CPU loop's, the
    counts equal, and every branch taken (grains resting and not, busy and not, asleep and
    woken)."""
    system = stepped
    rng = np.random.default_rng(11)
    sp, sleep, grains = _sleep_state(system, rng)
    n = len(system.grains)
    rows = system.contacts.rows()
    check = CheckArrays(np.ones(n, dtype=np.uint8), np.full(n, 7.0), np.ones(n, dtype=np.uint8))
    sides = {}
    for module in (cpu, gpu):
        state = (copy_bundle(grains), copy_bundle(sleep), copy_bundle(check),
                 copy_bundle(system.tallies()))
        g, sl, ch, tallies = state
        module.mark_resting(g, sl, 3e-5, sp, ch)
        module.add_contact_loads(system.contacts.slabs, g, rows, system.box, system.params,
                                 system.contact_law, ch)
        changes = [module.sleep_decide(g, tallies, system.wall_contacts.row, moving, sl, ch, sp)
                   for moving in (False, True)]
        module.freeze_tallies(sl, tallies, g.elastic_energy)
        woken = (rng.random(n) < 0.5).astype(np.uint8) if module is cpu else sides["woken"]
        sides["woken"] = woken.copy()
        woke = module.wake_marked(woken, sl)
        module.to_host()
        sides[module] = (state, changes, woke, woken)
    (cpu_state, cpu_changes, cpu_woke, cpu_marks), (gpu_state, gpu_changes, gpu_woke,
                                                    gpu_marks) = sides[cpu], sides[gpu]
    for a, b, label in zip(cpu_state, gpu_state, ("grains", "sleep", "check", "tallies")):
        assert_close(a, b, label)
    assert gpu_changes == cpu_changes and gpu_woke == cpu_woke > 0
    assert not cpu_marks.any() and not gpu_marks.any()  # the marks are cleared
    (slept, woke), (slept_near_wall, woke_near_wall) = cpu_changes
    assert slept > 0 and woke > 0 and woke_near_wall > 0  # a moving wall wakes its sleepers
    check_cpu = cpu_state[2]
    assert 0 < check_cpu.resting.sum() < n and 0 < check_cpu.busy.sum() < n
    assert check_cpu.load.max() > 0.0


def test_the_escape_check_matches_the_cpu(stepped):
    pos = stepped.grains.pos.copy()
    lo, hi = stepped.domain_lo, stepped.domain_hi
    assert cpu.first_outside(pos, lo, hi) == gpu.first_outside(pos, lo, hi) == -1
    gpu.to_host()  # host code that changes an array asks for the state first (to_host)
    pos[[7, 3], 2] = hi[2] + 1.0
    assert cpu.first_outside(pos, lo, hi) == gpu.first_outside(pos, lo, hi) == 3
    gpu.to_host()
    pos[2, 0] = np.nan
    assert cpu.first_non_finite(pos, stepped.grains.vel) == \
        gpu.first_non_finite(pos, stepped.grains.vel) == 2


def test_the_motion_check_reads_the_devices_velocities():
    """first_moving on both backends: -1 for a bed at rest, the first grain that moves or spins
    otherwise; and on the device it reads the device's copies, which kernels write after the
    host's (GrainSystem.motionless read the host's, stale there)."""
    vel, omega = np.zeros((54, 3)), np.zeros((54, 3))
    assert cpu.first_moving(vel, omega) == gpu.first_moving(vel, omega) == -1
    gpu.to_host()
    vel[9, 2], omega[4, 0] = 1e-9, -2.0
    assert cpu.first_moving(vel, omega) == gpu.first_moving(vel, omega) == 4
    gpu.to_host()
    pack = _pack(3, linear_spring_dashpot, "cuda")
    pack.run(1)  # the grains move on the device
    g = pack.grains
    gpu.to_host()
    moving = g.vel.copy()
    assert gpu.first_moving(g.vel, g.omega) >= 0
    gpu.MIRROR.device(g.vel).copy_to_device(np.zeros_like(g.vel))  # as a sleep check does
    gpu.MIRROR.device(g.omega).copy_to_device(np.zeros_like(g.omega))
    assert gpu.first_moving(g.vel, g.omega) == -1  # the device's zeros, not the host's copy
    np.testing.assert_array_equal(g.vel, moving)  # the host's is the older


@pytest.mark.parametrize("dim", [2, 3])
def test_a_short_grain_run_follows_the_cpu_run(dim):
    """40 sub-steps on each backend from the same pack: the lists are rebuilt and the walls
    marked on the way (kernels, and the first build's re-sort on the host), and the states
    agree."""
    runs = []
    for backend in ("cpu", "cuda"):
        system = _pack(dim, linear_spring_dashpot, backend)
        assert system.backend.__name__.endswith(backend)
        system.run(40)
        system.backend.to_host()
        runs.append(system)
    cpu_run, gpu_run = runs
    assert gpu_run.contacts.builds == cpu_run.contacts.builds >= 2
    assert gpu_run.wall_contacts.markings == cpu_run.wall_contacts.markings >= 2
    np.testing.assert_array_equal(gpu_run.grains.pid, cpu_run.grains.pid)
    assert_close(cpu_run.grains.arrays(), gpu_run.grains.arrays(), f"{dim}D run")
    _compare(cpu_run.contacts.rows(), gpu_run.contacts.rows(), f"{dim}D springs")
    assert_close(cpu_run.wall_contacts.rows(), gpu_run.wall_contacts.rows(), f"{dim}D walls")
    np.testing.assert_array_equal(gpu_run.contact_count, cpu_run.contact_count)
    moved = np.abs(cpu_run.grains.pos - _pack(dim, linear_spring_dashpot).grains.pos).max()
    assert moved > 0.02 * DIAMETER  # the pack moved


def test_the_list_builds_stay_on_the_device(monkeypatch):
    """After the first build (a re-sort of the grains in memory, on the host), sub-steps with
    list builds and wall markings copy nothing back: the slabs, the half list, the springs
    carried to it and the wall rows are kernels (backends/cuda_lists.py)."""
    system = _pack(3, linear_spring_dashpot, "cuda")
    system.run(1)
    copies_back = watch_copies_back(monkeypatch, gpu.MIRROR)
    builds, markings, resorts = (system.contacts.builds, system.wall_contacts.markings,
                                 system.resorts)
    system.run(40)
    assert system.contacts.builds >= builds + 1
    assert system.wall_contacts.markings >= markings + 1
    assert system.resorts == resorts
    assert not copies_back


def test_a_list_builds_buffers_are_made_on_the_device(monkeypatch):
    """The list builds' and wall markings' buffers (the table, its counts, springs and the full
    rows' scratch; the near counts, row numbers and new wall rows: backend.empty) are made in
    device memory, and a build without a re-sort reuses one identity order: after the first
    builds, sub-steps with list builds and markings copy no per-grain array and no wall row host
    to device (with np.zeros buffers, each build's and marking's went down, and so did a new
    identity order at every build)."""
    system = _pack(3, linear_spring_dashpot, "cuda")
    system.run(1)
    system.rebuild()  # after the set-up's copy back: the ids and the identity order go down
    n = len(system.grains)
    down = []
    to_device = gpu.MIRROR.cuda.to_device

    def counted(value, *args, **kwargs):
        if isinstance(value, np.ndarray) and value.ndim >= 1 and (
                value.shape[0] == n or value.ndim == 3 or value.dtype == np.bool_):
            down.append((value.shape, value.dtype))
        return to_device(value, *args, **kwargs)

    monkeypatch.setattr(gpu.MIRROR.cuda, "to_device", counted)
    builds, markings = system.contacts.builds, system.wall_contacts.markings
    system.run(40)
    assert system.contacts.builds >= builds + 1
    assert system.wall_contacts.markings >= markings + 1
    assert down == []


@pytest.mark.parametrize("stepping", ["single", "by-size", "at-rest"])
def test_a_resort_in_the_run_stays_on_the_device_and_follows_the_cpu(monkeypatch, stepping):
    """Two re-sorts of the grains in memory in the middle of a run (dem/system.py), with the
    single stepper, the step by size class and the sleepers: on the device they copy back only
    the permutation (host_values), never the state (to_host), and the run's states, springs,
    wall rows and tallies equal the CPU run's."""
    extra = ['dem.sleeping="at-rest"', "dem.sleep_check_every=4"] if stepping == "at-rest" \
        else []
    runs = []
    for backend in ("cpu", "cuda"):
        system = _pack(3, linear_spring_dashpot, backend, fine=stepping == "by-size",
                       extra=extra)
        system.run(6)
        copies_back = (watch_copies_back(monkeypatch, gpu.MIRROR) if backend == "cuda"
                       else [])
        for _ in range(2):
            system.rebuild(resort=True)
            assert not copies_back
            system.run(6)
        assert not copies_back  # the sleepers' checks too
        monkeypatch.undo()
        system.backend.to_host()
        runs.append(system)
    cpu_run, gpu_run = runs
    assert gpu_run.resorts == cpu_run.resorts == 3
    np.testing.assert_array_equal(gpu_run.grains.pid, cpu_run.grains.pid)
    assert_close(cpu_run.grains.arrays(), gpu_run.grains.arrays(), f"{stepping} run")
    _compare(cpu_run.contacts.rows(), gpu_run.contacts.rows(), f"{stepping} springs")
    assert_close(cpu_run.wall_contacts.rows(), gpu_run.wall_contacts.rows(), f"{stepping} walls")
    np.testing.assert_array_equal(gpu_run.contact_count, cpu_run.contact_count)
    assert not np.array_equal(cpu_run.grains.pid, np.arange(len(cpu_run.grains)))  # re-sorted


def test_a_grains_case_runs_with_outputs_as_on_the_cpu(tmp_path):
    """The grain impact through the runner: its series (contact time, rebound) and its last
    checkpoint as the CPU run's."""
    from sphdem.io.checkpoint import latest_valid_checkpoint, read_checkpoint
    from sphdem.io.series import read_series_columns

    results = []
    for backend in ("cpu", "cuda"):
        out = tmp_path / backend
        summary = sphdem.run_case(sphdem.load_case("grain-impact", [
            "time.max_steps=300", "time.output_interval=1e-4", "time.checkpoint_interval=2e-4",
            "output.progress=false", f"run.backend={backend}"]), out)
        arrays, _, _ = read_checkpoint(latest_valid_checkpoint(out / "checkpoints"))
        results.append((summary, read_series_columns(out / "series.csv"), arrays["grains"]))
    (s_cpu, rows_cpu, dem_cpu), (s_gpu, rows_gpu, dem_gpu) = results
    assert s_cpu["steps"] == s_gpu["steps"] > 0
    assert s_cpu["backend"] == {"name": "cpu", "phases_on_host": []}
    assert s_gpu["backend"] == {"name": "cuda", "phases_on_host": []}  # every phase on device
    assert_series_close(rows_cpu, rows_gpu)
    for name in ("pos", "vel", "omega"):
        np.testing.assert_allclose(dem_gpu[name], dem_cpu[name], rtol=TOLERANCE, atol=1e-18,
                                   err_msg=name)
    assert float(np.abs(rows_cpu["grain_vz"]).max()) > 0.0


#: sleeping grains that fall asleep within a few sub-steps of the moving pack: a short rest, a
#: sleep speed and a net force allowance above the pack's (its contacts overlap by about 7%),
#: a check every second sub-step
SLEEPY = ["dem.sleeping=at-rest", "dem.sleep_time=5e-6", "dem.sleep_speed=0.5",
          "dem.wake_speed=0.5", "dem.wake_force_change=1e5", "dem.sleep_check_every=2"]


def test_sleeping_grains_follow_the_cpu_run(monkeypatch):
    """dem.sleeping = "at-rest" on the CUDA backend (its checks and wakes are kernels,
    backends/cuda_sleep.py): 30 sub-steps of the 3D pack, in which grains fall asleep and wake
    again, copy no state back to the host (only the counts and, where they changed, the sleep
    flags) and end with the CPU run's counts, sleepers, rest times, loads, positions, velocities
    and forces (each contact law's load kernel: test_each_sleep_kernel_matches_the_cpu_loop)."""
    runs = []
    for backend in ("cpu", "cuda"):
        system = _pack(3, linear_spring_dashpot, backend, extra=SLEEPY)
        system.prepare()  # the list, and the sleepers' arrays with it
        copies_back = (watch_copies_back(monkeypatch, gpu.MIRROR) if backend == "cuda"
                       else [])
        system.run(30)
        assert not copies_back
        monkeypatch.undo()
        system.backend.to_host()
        runs.append(system)
    cpu_run, gpu_run = runs
    assert cpu_run.sleep.sleeps > 5 and cpu_run.sleep.wakes > 0  # grains slept and woke
    for name in ("rest_time", "load_reference", "external_reference", "frozen_contacts"):
        np.testing.assert_allclose(getattr(gpu_run.sleep, name), getattr(cpu_run.sleep, name),
                                   rtol=TOLERANCE, atol=1e-18, err_msg=name)
    assert (gpu_run.sleep.sleeps, gpu_run.sleep.wakes) == (cpu_run.sleep.sleeps,
                                                           cpu_run.sleep.wakes)
    np.testing.assert_array_equal(gpu_run.sleep.asleep, cpu_run.sleep.asleep)
    for name in ("pos", "vel", "omega", "force"):
        a, b = getattr(cpu_run.grains, name), getattr(gpu_run.grains, name)
        scale = float(np.abs(a).max())
        assert float(np.abs(a - b).max()) <= TOLERANCE * scale, name


def test_an_option_whose_loops_are_not_on_the_device_is_refused_by_key(monkeypatch):
    """The refusal (backends.backend_for, cuda.refusals) with an entry of NOT_YET, which lists
    none now: the error names the key and the way out."""
    monkeypatch.setattr(gpu, "NOT_YET", [("dem.contact", "hertz-mindlin", "a test's loops")])
    with pytest.raises(CaseError, match="dem.contact = 'hertz-mindlin': a test's loops .*"
                                        "run.backend = 'cpu'"):
        sphdem.Simulation(sphdem.load_case("grain-impact", [
            "run.backend=cuda", "output.progress=false", "dem.contact=hertz-mindlin"]))
    sphdem.Simulation(sphdem.load_case("grain-impact", [  # the other value runs
        "run.backend=cuda", "output.progress=false", "dem.contact=linear"]))


def test_a_bonded_pack_follows_the_cpu_run():
    """The pack with every touching pair bonded, the bonds weak enough that some break within
    30 sub-steps: forces, springs, the intact flags and the breaking tensions as on the CPU."""
    runs = []
    for backend in ("cpu", "cuda"):
        system = _pack(3, linear_spring_dashpot, backend)
        system.params = system.params._replace(bond_normal_strength=3e-2,
                                               bond_shear_strength=3e-2)
        created = system.create_bonds(0.05 * DIAMETER)
        system.run(30)
        system.backend.to_host()
        runs.append((system, created))
    (cpu_run, created), (gpu_run, gpu_created) = runs
    assert gpu_created == created > 20
    assert 0 < cpu_run.broken_bonds < created  # some broke, some held
    assert gpu_run.broken_bonds == cpu_run.broken_bonds
    np.testing.assert_array_equal(gpu_run.bond_intact, cpu_run.bond_intact)
    assert_close(cpu_run.grains.arrays(), gpu_run.grains.arrays(), "bonded")
    for name in ("bond_shear", "broken_tension"):
        a, b = getattr(cpu_run, name), getattr(gpu_run, name)
        np.testing.assert_allclose(b, a, rtol=0.0, atol=TOLERANCE * np.abs(a).max(),
                                   err_msg=name)


def test_a_run_by_size_class_follows_the_cpu_run():
    """The step per size class (substeps.BySize: the fine grains' contacts on their own
    sub-steps, the two parts' sums added by add_force_parts) on both backends."""
    runs = []
    for backend in ("cpu", "cuda"):
        system = _pack(3, linear_spring_dashpot, backend, fine=True)
        assert system.stepper.inner_steps >= 2
        system.run(12)
        system.backend.to_host()
        runs.append(system)
    cpu_run, gpu_run = runs
    assert gpu_run.substeps == cpu_run.substeps == 12 * cpu_run.stepper.inner_steps
    assert_close(cpu_run.grains.arrays(), gpu_run.grains.arrays(), "by size")
    for part in ("slow", "fast"):
        assert_close(getattr(cpu_run.stepper, part).sums(),
                      getattr(gpu_run.stepper, part).sums(), part)
    assert np.abs(cpu_run.stepper.fast.force).max() > 0.0  # the fine grains' contacts acted


SMALL_COLUMN = ["geometry.column_width=0.012", "geometry.column_height=0.012",
                "geometry.channel_length=0.04", "output.progress=false", "output.vtk=false"]


def test_a_deposited_column_collapses_on_the_device_as_on_the_cpu():
    """The column collapse (about 40 grains): the column is deposited on the CPU whatever
    run.backend names (the bed builder's settling checks read the host), and released; its
    first sub-steps, with the springs restored from the deposition, agree on both backends."""
    runs = []
    for backend in ("cpu", "cuda"):
        sim = sphdem.Simulation(sphdem.load_case("column-collapse", SMALL_COLUMN + [
            f"run.backend={backend}"]))
        assert sim.grains.backend.__name__.endswith(backend)
        start = sim.grains.grains.pos.copy()
        for _ in range(3):
            sim.advance()
        sim.state_on_host()
        runs.append((sim, start))
    (cpu_run, cpu_start), (gpu_run, gpu_start) = runs
    np.testing.assert_array_equal(gpu_start, cpu_start)  # one deposition, cached
    assert gpu_run.step == cpu_run.step > 0
    assert_close(cpu_run.grains.grains.arrays(), gpu_run.grains.grains.arrays(), "column")
    assert np.abs(cpu_run.grains.grains.vel).max() > 0.0  # released: the column moves

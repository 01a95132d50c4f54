"""Instability and conservation guards: injected faults stop the run with a message that says
which particle, where and when, a non-zero exit code, and the last state on disk."""
import numpy as np
import pytest

import sphdem
from sphdem.app import cli
from sphdem.io.checkpoint import latest_valid_checkpoint, read_checkpoint
from sphdem.runner import Runner
from sphdem.simulation import Simulation
from sphdem.step import InstabilityError


def _nan_fluid(sim):
    fluid = np.flatnonzero(sim.particles.kind == 0)
    sim.particles.acc[fluid[3]] = np.nan


def _nan_grain(sim):
    sim.grains.grains.pos[0, 2] = np.nan


def _nan_grain_velocity(sim):
    sim.grains.grains.vel[0, 2] = np.nan


def _leak_mass(sim):
    sim.particles.mass[np.flatnonzero(sim.particles.kind == 0)[0]] *= 1.01


def _lose_grain(sim):
    """What a bug that drops a grain would do: every per-grain array one shorter."""
    from sphdem.dem.contacts import ContactList

    system = sim.grains
    keep = np.arange(len(system.grains) - 1)
    system.grains.reorder(keep)
    for name in system._per_grain():
        setattr(system, name, getattr(system, name)[keep])
    system.contacts = ContactList(system.backend)
    system.rebuild()


CASES = {
    "fluid-nan": ("hydrostatic", ["sph.dx=0.03"], _nan_fluid, "non-finite", "fluid"),
    # the Verlet step has no second rates evaluation: only the step's extrema can see the NaN
    "fluid-nan-verlet": ("hydrostatic", ["sph.dx=0.03", "time.scheme=verlet"], _nan_fluid,
                         "non-finite", "fluid"),
    "grain-nan": ("grain-impact", [], _nan_grain, r"non-finite value \(NaN or inf\) at grain \d+", "grains"),
    "mass-leak": ("hydrostatic", ["sph.dx=0.03"], _leak_mass, "mass is not conserved", "fluid"),
    "coupled-grain-nan": ("hindered-settling", ["geometry.box_width=0.006",
                                                "geometry.box_height=0.01"], _nan_grain_velocity,
                          r"non-finite value \(NaN or inf\) at grain \d+", "grains"),
    "grain-lost": ("bed", ["geometry.bed_length=0.01", "geometry.bed_height=0.004"], _lose_grain,
                   "grains were lost", "grains"),
}


@pytest.mark.parametrize("label", CASES)
def test_fault_stops_the_run_and_saves_the_last_state(tmp_path, label):
    name, overrides, fault, words, vtk_set = CASES[label]
    case = sphdem.load_case(name, overrides + ["output.progress=false", "time.output_interval=1e-4"])
    runner = Runner(case, tmp_path / label)
    runner.sim.fault = (3 * (1 if case.has_fluid else case.dem.substeps_per_call), fault)
    with pytest.raises(InstabilityError, match=words) as err:
        runner.run()
    assert "t = " in str(err.value) and "saved" in str(err.value)
    summary = (tmp_path / label / "summary.json").read_text()
    assert '"status": "failed"' in summary
    assert latest_valid_checkpoint(tmp_path / label / "checkpoints") is not None
    assert (tmp_path / label / "vtk" / f"{vtk_set}_failure.vtu").exists()


def test_cli_exit_code_on_instability(tmp_path, monkeypatch, capsys):
    def hook(sim):
        if sim.step == 4:
            _nan_fluid(sim)

    monkeypatch.setattr(Simulation, "fault_hook", hook)
    code = cli.main(["run", "hydrostatic", "--out", str(tmp_path / "x"), "--quiet",
                     "--set", "sph.dx=0.03"])
    assert code == 3
    err = capsys.readouterr().err
    assert "unstable" in err and "fluid particle" in err and "Traceback" not in err


def test_kill_9_then_restart_equals_an_uninterrupted_run(tmp_path):
    """A run killed with SIGKILL (no chance to clean up) continues with --restart from its last
    complete checkpoint and ends where an uninterrupted run ends."""
    import os
    import signal
    import subprocess
    import sys
    import time

    from sphdem.io.checkpoint import checkpoint_files, read_checkpoint

    settings = ["--set", "sph.dx=0.05", "--set", "time.end=0.6", "--set",
                "time.checkpoint_interval=0.05", "--set", "output.vtk=false", "--quiet"]
    exe = [sys.executable, "-m", "sphdem.app.cli", "run", "dam-break"]
    killed = tmp_path / "killed"
    proc = subprocess.Popen(exe + ["--out", str(killed)] + settings)
    deadline = time.time() + 120
    while not checkpoint_files(killed / "checkpoints") and time.time() < deadline:
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert not (killed / "summary.json").exists()  # it died before finishing
    restarted = subprocess.run([sys.executable, "-m", "sphdem.app.cli", "run", "--out", str(killed),
                                "--restart", "--quiet"], capture_output=True, text=True)
    assert restarted.returncode == 0, restarted.stderr
    full = tmp_path / "full"
    subprocess.run(exe + ["--out", str(full)] + settings, check=True)

    def final(out):
        arrays, scalars, _ = read_checkpoint(latest_valid_checkpoint(out / "checkpoints"))
        sph = arrays["sph"]
        order = np.argsort(sph["pid"])
        return {k: sph[k][order] for k in ("pos", "vel", "rho")}, scalars

    a, sa = final(full)
    b, sb = final(killed)
    assert sa["step"] == sb["step"]
    for k in a:
        np.testing.assert_array_equal(b[k], a[k])  # bit-identical


def test_ctrl_c_writes_a_checkpoint_and_stops_cleanly(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    from sphdem.io.checkpoint import checkpoint_files

    out = tmp_path / "interrupted"
    proc = subprocess.Popen([sys.executable, "-m", "sphdem.app.cli", "run", "dam-break", "--out",
                             str(out), "--quiet", "--set", "sph.dx=0.05", "--set", "time.end=5",
                             "--set", "time.checkpoint_interval=0.05", "--set", "output.vtk=false"],
                            stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not checkpoint_files(out / "checkpoints") and time.time() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "Traceback" not in err
    summary = (out / "summary.json").read_text()
    assert '"status": "interrupted"' in summary and "--restart" in summary
    arrays, scalars, _ = read_checkpoint(latest_valid_checkpoint(out / "checkpoints"))
    assert 0 < scalars["time"] < 5.0  # the checkpoint of the moment it stopped


def test_a_checkpoint_cut_off_halfway_is_never_taken_for_valid(tmp_path):
    """Checkpoints are written to a temporary name and renamed; a file without the `complete`
    flag or a truncated file is skipped, and --restart takes the newest whole one."""
    case = sphdem.load_case("hydrostatic", ["sph.dx=0.03", "time.max_steps=4",
                                            "output.progress=false"])
    out = tmp_path / "run"
    sphdem.run_case(case, out)
    good = latest_valid_checkpoint(out / "checkpoints")
    newer = out / "checkpoints" / "checkpoint_999999998.h5"
    newer.write_bytes(good.read_bytes()[: good.stat().st_size // 2])  # cut off halfway
    import h5py

    unflagged = out / "checkpoints" / "checkpoint_999999999.h5"
    with h5py.File(unflagged, "w") as f:
        f.attrs["format_version"] = 1
    assert latest_valid_checkpoint(out / "checkpoints") == good
    again = sphdem.load_case("hydrostatic", ["sph.dx=0.03", "time.max_steps=6",
                                             "output.progress=false"])
    summary = sphdem.run_case(again, out, restart=True)
    assert summary["steps"] == 6


def test_read_only_run_directory_is_refused_at_start(tmp_path):
    import os

    if os.geteuid() == 0:
        pytest.skip("root can write to read-only directories")
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        with pytest.raises(Exception, match="cannot write to run directory"):
            Runner(sphdem.load_case("hydrostatic", ["sph.dx=0.03"]), locked / "run")
    finally:
        locked.chmod(0o700)


def test_unwritable_run_directory_is_refused_at_start(tmp_path):
    """A path that cannot be a directory (a file is in the way): refused before any step, with
    the reason (this holds for root too, unlike a read-only directory)."""
    from sphdem.runner import RunDirectoryError

    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(RunDirectoryError, match="cannot write to run directory"):
        Runner(sphdem.load_case("hydrostatic", ["sph.dx=0.03"]), blocker / "run")

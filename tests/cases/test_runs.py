"""Short runs of the built-in cases: outputs, conservation, restart, CLI."""
import json
import subprocess
import sys

import h5py
import meshio
import numpy as np
import pytest

import sphdem
from sphdem.io.checkpoint import latest_valid_checkpoint, read_checkpoint
from sphdem.io.series import read_series_columns
from sphdem.provenance import code_commit
from sphdem.io.vtk import PvdSeries


#: smaller grain regions, so that the bed cases build in seconds in the test run
QUICK = {"bed": ["geometry.bed_length=0.02", "geometry.bed_height=0.006"],
         "still-water-bed": ["geometry.tank_width=0.02", "geometry.bed_height=0.006",
                             "geometry.water_depth=0.02"],
         "hindered-settling": ["geometry.box_width=0.006", "geometry.box_height=0.01"],
         "column-collapse": ["geometry.column_width=0.012", "geometry.column_height=0.012",
                             "geometry.channel_length=0.04"],
         "seepage": ["geometry.column_width=0.018", "geometry.bed_height=0.006",
                     "geometry.water_height=0.005", "grains.diameter=1e-3", "sph.dx=0.002",
                     "bed.max_time=0.3"],
         "wall-jet": ["case.preset=coarse"], "reservoir-flushing": ["case.preset=coarse"]}


@pytest.mark.parametrize("name", sphdem.builtin_case_names())
def test_every_builtin_case_runs_a_few_steps(run_case, name):
    case = sphdem.load_case(name, QUICK.get(name, []))
    summary, out = run_case(name, "time.max_steps=5", *QUICK.get(name, []))
    # a grains-only run counts grain sub-steps, taken in blocks of dem.substeps_per_call
    block = 1 if case.has_fluid else case.dem.substeps_per_call
    assert summary["steps"] == -(-5 // block) * block
    sets = (["fluid", "boundary"] if case.has_fluid else []) + (["grains"] if case.has_grains else [])
    for f in ["case.toml", "series.csv", "summary.json"] + [f"{s}.pvd" for s in sets]:
        assert (out / f).exists(), f
    checkpoint = latest_valid_checkpoint(out / "checkpoints")
    assert checkpoint is not None
    # the result and the checkpoint name the code that made them
    assert summary["code"]["commit"] == code_commit() and summary["code"]["version"]
    assert summary["code"]["run_commits"] == [code_commit()]
    with h5py.File(checkpoint) as f:
        assert f.attrs["sphdem_commit"] == code_commit()
    # the resolved case re-loads and gives the same case
    again = sphdem.load_case(str(out / "case.toml"))
    assert again.sph.dx == case.sph.dx
    # ParaView files: the .pvd names .vtu files meshio can read with the particle count
    if case.has_fluid:
        assert again.fluid.sound_speed == pytest.approx(summary["sound_speed"])
        pvd = PvdSeries.read(out / "fluid.pvd")
        mesh = meshio.read(out / pvd.entries[-1][1])
        assert len(mesh.points) == summary["n_fluid"]
        assert "velocity" in mesh.point_data and "pressure" in mesh.point_data
    if case.has_grains:
        assert again.dem.dt == pytest.approx(summary["grain_dt"])
        # every grain sub-step of the run is counted: a fluid step carries several
        assert summary["grain_steps_per_second"] == pytest.approx(
            summary["n_grains"] * summary["grain_substeps"]
            / summary["wall_seconds"], rel=0.5)
        mesh = meshio.read(out / PvdSeries.read(out / "grains.pvd").entries[-1][1])
        assert len(mesh.points) == summary["n_grains"]
        assert {"velocity", "angular_velocity", "radius"} <= set(mesh.point_data)
        columns = read_series_columns(out / "series.csv")
        assert "grain_kinetic_energy" in columns and "broken_bonds" in columns


def test_mass_conserved_with_gate_and_outflow(run_case):
    """A gated column in an open-ended tank: the gate lifts, water runs out at x+ and is
    removed; fluid mass + outflow mass stays the initial mass exactly."""
    summary, out = run_case("dam-break", "geometry.column_width=0.2", "geometry.column_height=0.2",
                            "geometry.tank_length=0.4", "geometry.gate=true",
                            "geometry.open_end=true", "geometry.gate_lift_height=0.1",
                            "geometry.gate_lift_duration=0.05", "sph.dx=0.01", "time.end=0.6",
                            "output.vtk=false")
    s = read_series_columns(out / "series.csv")
    total = np.array(s["fluid_mass"]) + np.array(s["outflow_mass"])
    assert s["outflow_count"][-1] > 50  # water did leave
    assert np.all(np.abs(total - total[0]) <= 1e-12 * total[0])
    assert summary["final"]["n_fluid"] + summary["outflow_count"] == 400


def test_gate_follows_prescribed_lift():
    case = sphdem.load_case("dam-break", ["geometry.gate=true", "geometry.gate_lift_height=0.05",
                                          "geometry.gate_lift_duration=0.05"])
    sim = sphdem.Simulation(case)
    gate = sim.particles.kind == 2
    z0 = sim.particles.pos[gate, 2].copy()
    sim.move_boundaries(0.025)
    np.testing.assert_allclose(sim.particles.pos[gate, 2] - z0, 0.025, atol=1e-15)
    np.testing.assert_allclose(sim.particles.vel[gate, 2], 1.0)
    sim.move_boundaries(0.2)
    np.testing.assert_allclose(sim.particles.pos[gate, 2] - z0, 0.05, atol=1e-15)
    assert np.all(sim.particles.vel[gate] == 0.0)


def _final_state(out):
    arrays, scalars, _ = read_checkpoint(latest_valid_checkpoint(out / "checkpoints"))
    sph = arrays["sph"]
    order = np.argsort(sph["pid"])
    return {k: sph[k][order] for k in ("pos", "vel", "rho")}, scalars


@pytest.mark.parametrize("scheme", ["symplectic", "verlet"])
def test_restart_matches_uninterrupted_run(tmp_path, scheme):
    base = ["sph.dx=0.05", f"time.scheme={scheme}", "output.progress=false", "output.vtk=false"]
    n = 60
    full = sphdem.load_case("dam-break", base + [f"time.max_steps={2 * n}"])
    sphdem.run_case(full, tmp_path / "full")
    half = sphdem.load_case("dam-break", base + [f"time.max_steps={n}"])
    sphdem.run_case(half, tmp_path / "split")
    sphdem.run_case(full, tmp_path / "split", restart=True)
    a, sa = _final_state(tmp_path / "full")
    b, sb = _final_state(tmp_path / "split")
    assert sa["step"] == sb["step"] == 2 * n
    assert sb["time"] == pytest.approx(sa["time"], rel=1e-12)
    # the stop at max_steps re-sorted the split run where the full run did not: round-off
    for k in a:
        np.testing.assert_allclose(b[k], a[k], rtol=1e-9, atol=1e-11)
    rows = read_series_columns(tmp_path / "split" / "series.csv")
    assert rows["step"] == sorted(rows["step"])  # no duplicated rows after the restart


def test_cli_run_cases_and_errors(tmp_path):
    exe = [sys.executable, "-m", "sphdem.app.cli"]
    listing = subprocess.run(exe + ["cases"], capture_output=True, text=True, check=True).stdout
    for name in sphdem.builtin_case_names():
        assert name in listing
    out = tmp_path / "cli"
    r = subprocess.run(exe + ["run", "hydrostatic", "--out", str(out), "--quiet",
                              "--set", "time.max_steps=3"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "summary.json").read_text())["steps"] == 3
    again = subprocess.run(exe + ["run", "hydrostatic", "--out", str(out), "--quiet"],
                           capture_output=True, text=True)
    assert again.returncode == 2 and "--overwrite" in again.stderr
    bad = subprocess.run(exe + ["run", "hydrostatic", "--out", str(tmp_path / "x"),
                                "--set", "sph.dx=-1"], capture_output=True, text=True)
    assert bad.returncode == 2 and "sph.dx" in bad.stderr and "Traceback" not in bad.stderr


def _grain_state(out):
    arrays, scalars, _ = read_checkpoint(latest_valid_checkpoint(out / "checkpoints"))
    g = arrays["grains"]
    order = np.argsort(g["pid"])
    return {k: g[k][order] for k in ("pos", "vel", "omega")}, scalars


def test_grain_restart_matches_uninterrupted_run(tmp_path):
    """A collapsing column, stopped and restarted: the tangential springs and bonds come back
    from the checkpoint, so the two runs agree to round-off."""
    base = QUICK["column-collapse"] + ["output.progress=false", "output.vtk=false",
                                        "bonds.enabled=true", "bonds.normal_strength=1e-4"]
    n = 600  # grain sub-steps
    full = sphdem.load_case("column-collapse", base + [f"time.max_steps={2 * n}"])
    sphdem.run_case(full, tmp_path / "full")
    half = sphdem.load_case("column-collapse", base + [f"time.max_steps={n}"])
    sphdem.run_case(half, tmp_path / "split")
    summary = sphdem.run_case(full, tmp_path / "split", restart=True)
    a, sa = _grain_state(tmp_path / "full")
    b, sb = _grain_state(tmp_path / "split")
    assert sa["step"] == sb["step"] == 2 * n
    assert summary["final"]["broken_bonds"] > 0  # bonds broke, and the restart kept them broken
    for k in a:  # round-off (a stop at max_steps re-sorts where the full run may not)
        scale = np.abs(a[k]).max()
        np.testing.assert_allclose(b[k], a[k], rtol=0, atol=1e-12 * scale)


COUPLED_3D = {
    "settling-grain": ["geometry.tank_width=0.012", "geometry.tank_depth=0.012",
                       "geometry.water_height=0.02", "geometry.release_height=0.015",
                       "sph.dx=0.002"],
    "hindered-settling": ["geometry.box_width=0.0054", "geometry.box_depth=0.0054",
                          "geometry.box_height=0.006", "sph.dx=0.0006"],
    "still-water-bed": ["geometry.tank_width=0.008", "geometry.tank_depth=0.008",
                        "geometry.bed_height=0.004", "geometry.water_depth=0.01",
                        "grains.diameter=1e-3", "sph.dx=0.002"],
}


#: the 3D bed's run (its deposition included: 61 s in a cold CI cache, session 15) is long
@pytest.mark.parametrize("name", [pytest.param(name, marks=pytest.mark.long)
                                  if name == "still-water-bed" else name for name in COUPLED_3D])
def test_coupled_cases_run_in_3d(run_case, name):
    """Each coupled case is defined in 3D too: a short run exchanges forces both ways."""
    summary, out = run_case(name, "case.dim=3", "time.max_steps=20", *COUPLED_3D[name])
    final = summary["final"]
    assert summary["steps"] == 20 and summary["dim"] == 3
    assert final["grain_substeps"] >= 1 and final["exposed_grains"] > 0
    assert "grain_substeps" in read_series_columns(out / "series.csv")


#: the bed surface's hold carried through the checkpoint: with a rest speed no grain keeps,
#: columns are waiting to descend when the checkpoint is written
HELD_BED = ["coupling.bed_rest_rule=\"slow\"", "coupling.bed_rest_speed=1e-9",
            "coupling.bed_hold_time=0.003"]


@pytest.mark.parametrize("name,extra", [("still-water-bed", []), ("hindered-settling", []),
                                        ("still-water-bed", HELD_BED)],
                         ids=["still-water-bed", "hindered-settling", "still-water-bed-held"])
def test_coupled_restart_matches_uninterrupted_run(tmp_path, name, extra):
    """Water and grains stopped and restarted: grains (springs and fluid forces included),
    fluid and the bed boundary (and its hold) come back from the checkpoint. The split run
    stops where the full run writes a checkpoint (and rebuilds its lists as a restart would),
    so both runs agree to the last bit."""
    base = QUICK[name] + extra + ["output.progress=false", "output.vtk=false",
                                  "time.checkpoint_interval=0.004", "time.output_interval=0.002"]
    full = sphdem.load_case(name, base + ["time.end=0.008"])
    sphdem.run_case(full, tmp_path / "full")
    half = sphdem.load_case(name, base + ["time.end=0.004"])
    sphdem.run_case(half, tmp_path / "split")
    sphdem.run_case(full, tmp_path / "split", restart=True)
    a, sa = _grain_state(tmp_path / "full")
    b, sb = _grain_state(tmp_path / "split")
    assert sa["step"] == sb["step"] > 100
    for k in a:
        np.testing.assert_array_equal(b[k], a[k])
    fa, fb = (read_checkpoint(latest_valid_checkpoint(d / "checkpoints"))[0]["sph"]
              for d in (tmp_path / "full", tmp_path / "split"))
    for k in ("pos", "vel"):
        va, vb = (f[k][f["kind"] == 0][np.argsort(f["pid"][f["kind"] == 0])] for f in (fa, fb))
        np.testing.assert_array_equal(vb, va)


def test_restart_without_the_case_takes_the_checkpoints_and_its_cached_bed(tmp_path,
                                                                          monkeypatch):
    """`sphdem run --out DIR --restart --set time.end=...`: no case is given, so the run goes on
    with the checkpoint's case and the --set values. The values the first build derived (the
    sound speed, the grain step) are derived again rather than read back as explicit inputs,
    so the bed is the cached one (no second deposition) and the run equals an uninterrupted
    one."""
    import sphdem.case.grain_builders as builders
    from sphdem.app.cli import main

    name = "still-water-bed"
    base = QUICK[name] + ["output.progress=false", "output.vtk=false",
                          "time.checkpoint_interval=0.004", "time.output_interval=0.002"]
    sphdem.run_case(sphdem.load_case(name, base + ["time.end=0.008"]), tmp_path / "full")
    sphdem.run_case(sphdem.load_case(name, base + ["time.end=0.004"]), tmp_path / "split")

    def no_second_deposition(*args, **kwargs):
        raise AssertionError("the restart deposited the bed again")

    monkeypatch.setattr(builders, "_rain", no_second_deposition)
    monkeypatch.setattr(builders, "_rain_tiled", no_second_deposition)
    assert main(["run", "--out", str(tmp_path / "split"), "--restart", "--quiet",
                 "--set", "time.end=0.008"]) == 0
    a, sa = _grain_state(tmp_path / "full")
    b, sb = _grain_state(tmp_path / "split")
    assert sa["step"] == sb["step"] > 100
    for k in a:
        np.testing.assert_array_equal(b[k], a[k])


@pytest.mark.parametrize("name", ["hydrostatic", "column-collapse"])
def test_report_makes_figures(run_case, name, figures_seen):
    """The figures show the run's own series and its last state: the plotted lines are the
    columns of series.csv, the snapshot has one marker per particle of the last output."""
    from sphdem.app.report import GRAIN_GAUGE_PLOTS, make_report

    summary, out = run_case(name, "time.max_steps=100", "time.output_interval=1e-6",
                            *QUICK.get(name, []))
    figures = make_report(out)
    series = {k: np.asarray(v) for k, v in read_series_columns(out / "series.csv").items()}
    assert len(series["time"]) > 3
    expected = {"series.png", "snapshot.png"} if name == "hydrostatic" else \
        {"grain_series.png", "grain_snapshot.png"}
    assert expected <= {f.name for f in figures} <= set(figures_seen)
    if name == "hydrostatic":
        speed_axes = figures_seen["series.png"][1]
        assert speed_axes["ylabel"].startswith("max speed")
        _, t, v = speed_axes["lines"][0]
        np.testing.assert_array_equal(t, series["time"])
        np.testing.assert_array_equal(v, series["max_speed"])
        snapshot = figures_seen["snapshot.png"][0]
        assert len(snapshot["points"][0]) == summary["n_fluid"]
    else:
        key, label = GRAIN_GAUGE_PLOTS[name]
        gauge_axes = figures_seen["grain_series.png"][2]
        assert gauge_axes["ylabel"] == label
        np.testing.assert_array_equal(gauge_axes["lines"][0][2], series[key])
        assert figures_seen["grain_snapshot.png"][0]["shapes"][0] == summary["n_grains"]


def test_a_restart_may_switch_how_the_porosity_is_summed_but_not_the_physics(tmp_path):
    """`--set coupling.porosity_sum="lattice"` on a restart goes on with the lattice sums (a
    method, not a model: the grains end within 1e-3 d50 of the uninterrupted pair-sum run);
    a physics key changed on a restart is refused, by name."""
    from sphdem.app.cli import main
    from sphdem.runner import RunDirectoryError

    name = "still-water-bed"
    base = QUICK[name] + ["output.progress=false", "output.vtk=false",
                          "time.checkpoint_interval=0.004", "time.output_interval=0.002"]
    sphdem.run_case(sphdem.load_case(name, base + ["time.end=0.008"]), tmp_path / "full")
    sphdem.run_case(sphdem.load_case(name, base + ["time.end=0.004"]), tmp_path / "split")
    with pytest.raises(RunDirectoryError, match="coupling.porosity_floor"):
        sphdem.run_case(None, tmp_path / "split", restart=True,
                        overrides=["time.end=0.008", "coupling.porosity_floor=0.3"])
    assert main(["run", "--out", str(tmp_path / "split"), "--restart", "--quiet", "--set",
                 "time.end=0.008", "--set", 'coupling.porosity_sum="lattice"']) == 0
    assert 'porosity_sum = "lattice"' in (tmp_path / "split" / "case.toml").read_text()
    a, sa = _grain_state(tmp_path / "full")
    b, sb = _grain_state(tmp_path / "split")
    assert sa["step"] == sb["step"]
    d50 = sphdem.load_case(name, base).grains.diameter
    assert np.abs(b["pos"] - a["pos"]).max() < 1e-3 * d50


def test_a_key_newer_than_the_checkpoint_is_named_and_free_on_a_restart(capsys):
    """A checkpoint written before a key existed does not spell it out: a restart takes the
    value asked for (here the old behaviour), says so on stderr, and still refuses a change
    to a key the checkpoint does spell out."""
    import tomli_w

    from sphdem.runner import RunDirectoryError, keys_in_text, restart_case

    saved = sphdem.load_case("still-water-bed")
    text = saved.model_dump(mode="json", exclude_none=True)
    del text["coupling"]["displaced_weight"]
    saved_keys = keys_in_text(tomli_w.dumps(text))
    old = sphdem.load_case("still-water-bed", ["coupling.displaced_weight=false"])
    assert restart_case(old, saved, saved_keys) is old
    assert "predates coupling.displaced_weight = False" in capsys.readouterr().err
    with pytest.raises(RunDirectoryError, match="coupling.displaced_weight"):
        restart_case(old, saved)
    changed = sphdem.load_case("still-water-bed", ["coupling.displaced_weight=false",
                                                   "coupling.porosity_floor=0.3"])
    with pytest.raises(RunDirectoryError, match="coupling.porosity_floor"):
        restart_case(changed, saved, saved_keys)

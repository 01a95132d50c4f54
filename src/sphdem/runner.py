"""The run loop: a run directory, outputs as the run goes, checkpoints, restart and progress."""
import json
import shutil
import signal
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import tomli_w

from .analysis.gauges import CASE_GAUGE_NAMES, DIAGNOSTIC_NAMES, case_gauges, channel_profile, diagnostics
from .analysis.coupled_gauges import COUPLING_DIAGNOSTIC_NAMES, CoupledGauges, coupling_diagnostics
from .analysis.flume_gauges import flume_summary, truncate_profiles
from .analysis.grain_gauges import GRAIN_DIAGNOSTIC_NAMES, GrainGauges, grain_diagnostics
from .analysis.references import MEASURED_SCOUR_DEPTH
from .backends import host_phases
from .case.schema import Case, case_from_dict, load_case
from .io.checkpoint import checkpoint_files, latest_valid_checkpoint, read_checkpoint, write_checkpoint
from .io.series import SeriesWriter
from .io.vtk import PvdSeries, write_points
from .progress import Progress
from .provenance import code_commit, provenance
from .simulation import Simulation
from .state import FLUID
from .step import InstabilityError

#: checkpoints kept in a run directory (older ones are removed)
CHECKPOINTS_KEPT = 2
#: a run whose water's wall guard moved more particles than this ends with status "warning":
#: the guard is a safeguard, and a model that leans on it is not clean (issue 18)
WALL_GUARD_WARNING_COUNT = 100
WARNING = "warning"


class RunDirectoryError(RuntimeError):
    pass


def resolved_case_dict(case: Case, sim: Simulation) -> dict:
    """The case with every default, and the values derived at build time written in."""
    data = case.model_dump(mode="json", exclude_none=True)
    if case.has_fluid:
        data["fluid"]["sound_speed"] = float(sim.sound_speed)
    if sim.grains is not None:
        data["dem"]["dt"] = float(sim.grains.dt)
        data["dem"]["tangential_stiffness"] = float(sim.grains.params.tangential_stiffness)
    if sim.coupling is not None:
        data["dem"]["dt"] = float(sim.coupling.grain_step)
        data["coupling"]["slab_thickness"] = float(sim.coupling.slab)
    return data


#: keys that the resolved case.toml fills in when the user left them out
DERIVED_KEYS = (("fluid", "sound_speed"), ("dem", "dt"), ("dem", "tangential_stiffness"),
                ("coupling", "slab_thickness"))


def checkpoint_case(case_text: str, scalars: dict, overrides=()) -> Case:
    """The case saved in a checkpoint (its case text and scalars, from read_checkpoint), with
    `overrides` (key=value) applied. The values that the build derived (DERIVED_KEYS) and the
    user had left out are left out again, so that the build derives them the same way and finds
    the same cached bed (a bed is cached by the case's grain and DEM inputs, where an explicit
    dem.dt is another input than a derived one)."""
    data = tomllib.loads(case_text)
    derived = str(scalars.get("derived_keys", ""))
    for key in filter(None, derived.split(",")):
        section, name = key.split(".")
        if isinstance(data.get(section), dict):
            data[section].pop(name, None)
    return load_case(data, list(overrides))


def derived_keys(case: Case) -> str:
    """The DERIVED_KEYS that `case` leaves to the build, as 'section.key,...'."""
    return ",".join(f"{section}.{key}" for section, key in DERIVED_KEYS
                    if getattr(getattr(case, section, None), key, None) is None)


#: sections that a restart may change (how long to run and what to write), not the physics
RESTART_MUTABLE = ("time", "output")
#: keys of how a sum is taken, not of what is modelled: a restart may switch them (a long run
#: can move to the cheaper method; it then no longer matches an uninterrupted run bit for bit)
RESTART_SWITCHABLE = (("coupling", "porosity_sum"), ("coupling", "porosity_lattice_cells"))


def keys_in_text(case_text: str) -> set:
    """(section, key) of every key that a saved case.toml spells out."""
    data = tomllib.loads(case_text)
    return {(section, key) for section, body in data.items() if isinstance(body, dict)
            for key in body}


def restart_case(requested: Case | None, saved: Case, saved_keys: set | None = None) -> Case:
    """The case a restart continues with: the requested one, whose physics must equal the
    checkpoint's; only the sections in RESTART_MUTABLE may differ. Keys that the checkpoint's
    case does not spell out (`saved_keys` leaves them out: they came in a later version) are
    free, and are named on stderr with the value they take."""
    if requested is None:
        return saved
    a = requested.model_dump(mode="json", exclude=set(RESTART_MUTABLE))
    b = saved.model_dump(mode="json", exclude=set(RESTART_MUTABLE))
    for section, key in DERIVED_KEYS:
        if a[section].get(key) is None:
            a[section][key] = b[section].get(key)

    def newer(sec, k):
        # TOML holds no None: a key left out of the text with a non-None default is newer
        return saved_keys is not None and (sec, k) not in saved_keys and b[sec][k] is not None

    later = [f"{sec}.{k} = {a.get(sec, {}).get(k)!r}" for sec in b if isinstance(b[sec], dict)
             for k in b[sec] if newer(sec, k)]
    if later:
        print("sphdem: --restart: the checkpoint's case predates " + ", ".join(later) +
              " (taken as given; --set them to change)", file=sys.stderr)
    diffs = [f"{sec}.{k}" for sec in b for k in b[sec]
             if isinstance(b[sec], dict) and a.get(sec, {}).get(k) != b[sec][k]
             and (sec, k) not in RESTART_SWITCHABLE and not newer(sec, k)]
    if diffs:
        switchable = ", ".join(f"{sec}.{k}" for sec, k in RESTART_SWITCHABLE)
        raise RunDirectoryError("--restart: the case differs from the checkpoint's in "
                                f"{', '.join(diffs)}; only {', '.join(RESTART_MUTABLE)} "
                                f"(and {switchable}) may change")
    return requested


def prepare_directory(out: Path, overwrite: bool, restart: bool) -> None:
    out = Path(out)
    if out.exists() and not restart:
        if any(out.iterdir()):
            if not overwrite:
                raise RunDirectoryError(f"run directory '{out}' is not empty: choose another --out, "
                                        "pass --overwrite to replace it, or --restart to continue it")
            shutil.rmtree(out)
    try:
        (out / "vtk").mkdir(parents=True, exist_ok=True)
        (out / "checkpoints").mkdir(exist_ok=True)
        probe = out / ".write-test"
        probe.write_bytes(b"\0" * 65536)
        probe.unlink()
    except OSError as err:
        raise RunDirectoryError(f"cannot write to run directory '{out}': {err.strerror or err}. "
                                "Choose a writable --out with free space") from None


def write_state_vtk(out: Path, sim, tag: str, pvd: dict) -> None:
    """The VTK files of every particle set of `sim` (grains, fluid, boundary) under out/vtk;
    a numbered tag is also added to the set's .pvd series in `pvd`."""
    if "grains" in pvd:
        g = sim.grains.grains
        name = f"vtk/grains_{tag}.vtu"
        write_points(out / name, g.pos, {
            "velocity": g.vel, "angular_velocity": g.omega, "radius": g.radius,
            "diameter": 2.0 * g.radius, "id": g.pid, "kind": g.kind.astype(np.int32),
            "contacts": sim.grains.contact_count})
        if tag[0].isdigit():
            pvd["grains"].add(sim.time, name)
    if "fluid" not in pvd:
        return
    p = sim.particles
    for set_name, mask in (("fluid", p.kind == FLUID), ("boundary", p.kind != FLUID)):
        name = f"vtk/{set_name}_{tag}.vtu"
        write_points(out / name, p.pos[mask], {
            "velocity": p.vel[mask], "density": p.rho[mask], "pressure": p.pressure[mask],
            "porosity": p.porosity[mask], "id": p.pid[mask],
            "kind": p.kind[mask].astype(np.int32)})
        if tag[0].isdigit():
            pvd[set_name].add(sim.time, name)


class Runner:
    """Runs a Simulation into a run directory."""

    def __init__(self, case: Case | None, out: Path, overwrite: bool = False,
                 restart: bool = False, progress: bool | None = None, overrides=()):
        """`case` None with `restart`: the checkpoint's case, with `overrides` applied."""
        code_commit()  # taken now: building the scene (a bed's deposition) can take minutes
        self.out = Path(out)
        if restart:
            ckpt = latest_valid_checkpoint(self.out / "checkpoints")
            if ckpt is None:
                raise RunDirectoryError(f"--restart: no complete checkpoint in '{self.out}/checkpoints'")
            arrays, scalars, case_text = read_checkpoint(ckpt)
            if case is None:
                case = checkpoint_case(case_text, scalars, overrides)
            case = restart_case(case, case_from_dict(tomllib.loads(case_text)),
                                keys_in_text(case_text))
        prepare_directory(self.out, overwrite, restart)
        self.case = case
        self.sim = Simulation(case)
        self.sim.on_failure = self._save_failure_state
        self.case_text = tomli_w.dumps(resolved_case_dict(case, self.sim))
        (self.out / "case.toml").write_text(self.case_text)
        self.grain_gauges = GrainGauges(case, self.sim.grain_scene.info) \
            if self.sim.grains is not None else None
        self.columns = DIAGNOSTIC_NAMES + ["wall_time", "steps_per_second"] + \
            CASE_GAUGE_NAMES.get(case.geometry.kind, [])
        if self.grain_gauges is not None:
            self.columns += GRAIN_DIAGNOSTIC_NAMES + self.grain_gauges.names()
        self.coupled_gauges = CoupledGauges(self.sim) if case.is_coupled else None
        if self.coupled_gauges is not None:
            self.columns += COUPLING_DIAGNOSTIC_NAMES + self.coupled_gauges.names()
        self.flume = self.coupled_gauges.flume if self.coupled_gauges is not None else None
        self.output_index = 0
        self.next_output = 0.0
        self.next_checkpoint = case.time.checkpoint_interval
        self.wall_before = 0.0
        self.run_commits = []  # the commits that computed this run, oldest first
        sets = (("fluid", "boundary") if case.has_fluid else ()) + \
            (("grains",) if self.sim.grains is not None else ())
        self.pvd = {s: PvdSeries(self.out / f"{s}.pvd") for s in sets}
        resume_step = None
        if restart:
            self.sim.restore(arrays, scalars)
            self.output_index = int(scalars["output_index"])
            self.next_output = float(scalars["next_output"])
            self.next_checkpoint = float(scalars["next_checkpoint"])
            self.wall_before = float(scalars["wall_seconds"])
            self.run_commits = [c for c in str(scalars.get("run_commits", "unknown")).split(",")
                                if c]
            resume_step = self.sim.step
            truncate_profiles(self.out / "profiles.csv", self.sim.time)
            for s in self.pvd:
                self.pvd[s] = PvdSeries.read(self.out / f"{s}.pvd")
                self.pvd[s].truncate(self.sim.time)
        if code_commit() not in self.run_commits:
            self.run_commits.append(code_commit())
        self.series = SeriesWriter(self.out / "series.csv", self.columns, resume_step)
        self.show_progress = case.output.progress if progress is None else progress
        self.start_wall = time.perf_counter()
        self.start_step = self.sim.step
        self.start_grain_substeps = self.sim.grains.substeps if self.sim.grains is not None \
            else 0
        self.status = "running"
        self.message = ""

    # ---- outputs ------------------------------------------------------------------------
    def wall_seconds(self) -> float:
        return self.wall_before + time.perf_counter() - self.start_wall

    def write_output(self) -> None:
        with self.sim.timers("output"):
            self._write_output()

    def _write_output(self) -> None:
        sim = self.sim
        sim.state_on_host()
        sim.check_conservation()
        row = diagnostics(sim)
        row.update(self.gauges())
        wall = self.wall_seconds()
        row["wall_time"] = wall
        steps = sim.step - self.start_step
        row["steps_per_second"] = steps / max(time.perf_counter() - self.start_wall, 1e-9)
        self.series.append(row)
        if self.case.output.vtk:
            self.write_vtk(f"{self.output_index:06d}")
        if self.flume is not None:
            self.flume.write_profile(self.out / "profiles.csv", sim)
        self.output_index += 1
        self.next_output += self.case.time.output_interval

    def gauges(self) -> dict:
        values = case_gauges(self.sim)
        if self.grain_gauges is not None:
            values.update(grain_diagnostics(self.sim.grains))
            values.update(self.grain_gauges.values(self.sim))
        if self.coupled_gauges is not None:
            values.update(coupling_diagnostics(self.sim))
            values.update(self.coupled_gauges.values(self.sim))
        return values

    def write_vtk(self, tag: str) -> None:
        write_state_vtk(self.out, self.sim, tag, self.pvd)

    def write_checkpoint(self, going_on: bool = True) -> Path:
        """A checkpoint of the current state; when the run is going on, the lists are rebuilt
        after it exactly as a restart from it would (bit-identical restarts)."""
        sim = self.sim
        sim.state_on_host()
        scalars = dict(sim.state_scalars(), output_index=self.output_index,
                       next_output=self.next_output, next_checkpoint=self.next_checkpoint,
                       wall_seconds=self.wall_seconds(), derived_keys=derived_keys(self.case),
                       run_commits=",".join(self.run_commits))
        path = self.out / "checkpoints" / f"checkpoint_{sim.step:09d}.h5"
        with sim.timers("output"):
            write_checkpoint(path, sim.state_arrays(), scalars, self.case_text)
        if going_on:
            sim.rebuild_lists_as_a_restart_would()
        for old in checkpoint_files(self.out / "checkpoints")[:-CHECKPOINTS_KEPT]:
            old.unlink(missing_ok=True)
        return path

    def _save_failure_state(self, message: str) -> str:
        try:
            path = self.write_checkpoint(going_on=False)  # the state may hold NaNs
            self.write_vtk("failure")
            sets = " and ".join(f"{self.out}/vtk/{s}_failure.vtu" for s in self.pvd
                                if s != "boundary")
            return f"\nThe last state was saved to {path} and {sets} for inspection."
        except Exception as err:  # noqa: BLE001 - never mask the original failure
            return f"\n(saving the last state failed too: {err})"

    def write_summary(self) -> dict:
        sim = self.sim
        sim.state_on_host()
        # one instant for every rate: the final gauges below may take seconds (a loop's first
        # compilation), and must not count in the throughputs
        elapsed = max(time.perf_counter() - self.start_wall, 1e-9)
        wall = self.wall_seconds()
        steps = sim.step
        n = len(sim.particles)
        summary = {
            "case": self.case.case.name, "status": self.status, "message": self.message,
            "code": {**provenance(), "run_commits": self.run_commits},
            "dim": sim.dim, "time": sim.time, "steps": steps,
            "wall_seconds": wall, "phase_seconds": sim.timers.as_dict(),
            "backend": {"name": self.case.run.backend,
                        "phases_on_host": host_phases(sim.backend, self.case)},
            "final": {**diagnostics(sim), **self.gauges()},
        }
        if self.case.has_fluid:
            summary.update({
                "n_fluid": sim.n_fluid, "n_boundary": n - sim.n_fluid,
                "outflow_count": sim.outflow_count, "outflow_mass": sim.outflow_mass,
                "drained_count": sim.drained_count, "drained_mass": sim.drained_mass,
                "fluid_wall_corrections": sim.fluid_wall_corrections,
                "particle_steps_per_second": n * (steps - self.start_step) / elapsed,
                "neighbour_rebuilds": sim.rebuilds, "sound_speed": sim.sound_speed,
                "smoothing_length": sim.h})
        if sim.grains is not None:
            grains = sim.grains
            summary.update({
                "n_grains": len(grains.grains),
                "grain_dt": sim.coupling.grain_step if sim.coupling is not None else grains.dt,
                "grain_substeps": grains.substeps, "contact_list_builds": grains.contacts.builds,
                "grain_steps_per_second": len(grains.grains)
                * (grains.substeps - self.start_grain_substeps) / elapsed,
                "grains": {k: v for k, v in sim.grain_scene.info.items()}})
        if sim.coupling is not None:
            c = sim.coupling
            summary["coupling"] = {
                "slab_thickness": c.slab if sim.dim == 2 else None,
                "grain_step_limit": c.grain_step, "last_grain_substeps": c.substeps,
                "bed_boundary": c.bed_lattice is not None}
        if self.case.geometry.kind == "channel":
            z, u = channel_profile(sim)
            np.savetxt(self.out / "profile.csv", np.column_stack([z, u]), delimiter=",",
                       header="y,u", comments="", fmt="%.10g")
        if self.flume is not None and (self.out / "series.csv").exists():
            summary[self.case.geometry.kind.replace("-", "_")] = flume_summary(
                self.case.geometry.kind, self.out / "series.csv", MEASURED_SCOUR_DEPTH)
        (self.out / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
        return summary

    def _flag_wall_guard(self) -> None:
        """Status "warning", with the count in the message and on stderr, when the wall guard
        fired more than WALL_GUARD_WARNING_COUNT times."""
        count = self.sim.fluid_wall_corrections
        if count <= WALL_GUARD_WARNING_COUNT:
            return
        self.status = WARNING
        self.message = (f"the water's wall guard moved {count} fluid particles out of the floors "
                        f"(more than {WALL_GUARD_WARNING_COUNT}): the run completed, but not "
                        "cleanly (summary fluid_wall_corrections)")
        print(f"sphdem: warning: {self.message}", file=sys.stderr)

    def _step_detail(self) -> str:
        c = self.sim.coupling
        if c is None:
            return ""
        return f" (grains {self.sim.grains.dt:.3g} s x {c.substeps})"

    # ---- the loop -----------------------------------------------------------------------
    def _stop_requested(self, *_):
        self._interrupted = True

    def run(self) -> dict:
        sim = self.sim
        case = self.case
        self._interrupted = False
        previous = signal.signal(signal.SIGINT, self._stop_requested) \
            if _main_thread() else None
        progress = Progress(case.time.end, enabled=self.show_progress, start_time=sim.time,
                            log_path=self.out / "progress.log")
        try:
            if sim.step == 0:
                sim.move_boundaries(0.0)
                self.write_output()
            while sim.time < case.time.end:
                if case.time.max_steps is not None and sim.step >= case.time.max_steps:
                    self.status = "stopped at time.max_steps"
                    break
                sim.advance()
                if sim.time >= self.next_output - 1e-12:
                    self.write_output()
                if sim.time >= self.next_checkpoint:
                    self.next_checkpoint += case.time.checkpoint_interval
                    self.write_checkpoint()
                progress.update(sim.time, sim.step, sim.last_dt, self._step_detail())
                if self._interrupted:
                    self.status = "interrupted"
                    self.message = "stopped by Ctrl-C; continue with --restart"
                    break
            else:
                self.status = "completed"
                self._flag_wall_guard()
            self.write_checkpoint()
        except InstabilityError as err:
            self.status = "failed"
            self.message = str(err)
            raise
        finally:
            progress.close()
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
            self.write_summary()
        return json.loads((self.out / "summary.json").read_text())


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def run_case(case: Case | None, out, overwrite=False, restart=False, progress=None,
             overrides=()) -> dict:
    """Run a case into directory `out`; returns the summary. With `restart` and no case, the
    run goes on with the checkpoint's case and `overrides` (key=value) applied to it."""
    return Runner(case, Path(out), overwrite=overwrite, restart=restart, progress=progress,
                  overrides=overrides).run()

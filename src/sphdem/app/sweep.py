"""`sphdem sweep SWEEP.toml`: a set of runs of one case, in parallel on Dask (a local cluster by
default, or a scheduler's address), each in its own run directory. A run whose summary says it
completed is skipped, so an interrupted sweep resumes. The results go into one table, CSV and
Markdown, in the form of the paper's Table 2.

A sweep file:

    [sweep]
    name = "table2"
    case = "wall-jet"            # built-in name, or a case file relative to the sweep file
    set = ["case.preset=paper"]  # overrides common to every run
    reference = "profile.csv"    # optional measured bed profile (x,z) for the Eq. 38 norm
    baseline = "case03"          # the run whose final profile the others are compared with
                                 # by Eq. 38 (the sensitivity; default: the first run)
    workers = 2                  # local cluster size (default: one per two cores)

    [[runs]]
    name = "case03"
    set = ["inflow.alpha_s0=0", "fluid.viscosity=0.001"]

    [grid]                       # or (and) a grid: every combination becomes a run
    "inflow.alpha_s0" = [0.001, 0.002]
"""
import csv
import itertools
import json
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..case.schema import CaseError, load_case

#: the columns of the table: (heading, where it comes from in the run's summary)
TABLE_COLUMNS = [("alpha_s0", "inflow.alpha_s0"), ("mu0", "fluid.viscosity")]
#: the times [s] at which the table reads D/L off series.csv (the paper's Table 2 and Fig. 9)
DEPTH_TO_LENGTH_TIMES = (1.0, 2.0, 3.0)
COMPLETED = "completed"


@dataclass
class SweepRun:
    name: str
    overrides: list
    values: dict = field(default_factory=dict)  # the swept keys and their values


@dataclass
class Sweep:
    name: str
    case: str
    common: list
    runs: list
    reference: str | None
    workers: int
    baseline: str | None = None  # default: the first run


def _label(values: dict) -> str:
    return "_".join(f"{k.split('.')[-1]}={v:g}" if isinstance(v, float) else
                    f"{k.split('.')[-1]}={v}" for k, v in values.items())


def read_sweep(path) -> Sweep:
    """A sweep file, checked: every run's case is loaded (and so validated) before any starts."""
    path = Path(path)
    if not path.exists():
        raise CaseError(f"sweep file '{path}' does not exist")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise CaseError(f"sweep file '{path}' is not valid TOML: {err}") from None
    head = data.get("sweep")
    if not isinstance(head, dict) or "case" not in head:
        raise CaseError(f"sweep file '{path}': needs a [sweep] table with sweep.case "
                        "(a built-in name or a case file)")
    unknown = set(data) - {"sweep", "runs", "grid"}
    if unknown:
        raise CaseError(f"sweep file '{path}': unknown table(s) {sorted(unknown)}; allowed: "
                        "sweep, runs, grid")
    case = str(head["case"])
    if case.endswith(".toml"):
        case = str((path.parent / case).resolve())
    common = [str(s) for s in head.get("set", [])]
    runs = []
    for i, item in enumerate(data.get("runs", [])):
        if not isinstance(item, dict) or "set" not in item:
            raise CaseError(f"sweep file '{path}': runs[{i}] needs runs.set (a list of "
                            "key=value overrides)")
        overrides = [str(s) for s in item["set"]]
        values = dict(s.split("=", 1) for s in overrides if "=" in s)
        runs.append(SweepRun(str(item.get("name", f"run{i:02d}")), overrides,
                             {k: _number(v) for k, v in values.items()}))
    grid = data.get("grid", {})
    if grid:
        keys = list(grid)
        for key in keys:
            if not isinstance(grid[key], list) or not grid[key]:
                raise CaseError(f"sweep file '{path}': grid.\"{key}\" must be a non-empty list")
        for combo in itertools.product(*(grid[k] for k in keys)):
            values = dict(zip(keys, combo))
            runs.append(SweepRun(_label(values), [f"{k}={v}" for k, v in values.items()], values))
    if not runs:
        raise CaseError(f"sweep file '{path}': no runs: give [[runs]] entries or a [grid]")
    names = [r.name for r in runs]
    if len(set(names)) != len(names):
        raise CaseError(f"sweep file '{path}': run names repeat: {names}")
    for run in runs:
        load_case(case, common + run.overrides)  # a bad run is refused before any starts
    reference = head.get("reference")
    if reference is not None:
        reference = str((path.parent / reference).resolve())
    workers = int(head.get("workers", max(1, (os.cpu_count() or 2) // 2)))
    baseline = str(head.get("baseline", names[0]))
    if baseline not in names:
        raise CaseError(f"sweep file '{path}': sweep.baseline = {baseline!r} is not a run; "
                        f"use one of {names}")
    return Sweep(str(head.get("name", path.stem)), case, common, runs, reference, workers,
                 baseline)


def _number(text: str):
    try:
        return float(text)
    except ValueError:
        return text


def run_one(case: str, overrides: list, out: str, threads: int) -> dict:
    """One run of the sweep (on a Dask worker): skipped when already complete."""
    import numba

    from ..io.checkpoint import latest_valid_checkpoint
    from ..runner import run_case

    summary_path = Path(out) / "summary.json"
    if summary_path.exists():
        summary = json.loads(summary_path.read_text())
        if summary.get("status") in (COMPLETED, "warning"):  # finished, perhaps not cleanly
            return dict(summary, skipped=True)
    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    restart = latest_valid_checkpoint(Path(out) / "checkpoints") is not None
    summary = run_case(load_case(case, overrides + ["output.progress=false"]), Path(out),
                       overwrite=not restart, restart=restart)
    return dict(summary, skipped=False)


def run_sweep(sweep: Sweep, out: Path, scheduler: str | None = None) -> list[dict]:
    """Every run of the sweep on Dask; returns one row per run (also written as the table)."""
    from dask.distributed import Client, LocalCluster, wait

    out.mkdir(parents=True, exist_ok=True)
    cores = os.cpu_count() or 1
    if scheduler:
        client, cluster = Client(scheduler), None
        threads = 1
    else:
        cluster = LocalCluster(n_workers=sweep.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
        threads = max(1, cores // sweep.workers)
    try:
        futures = [client.submit(run_one, sweep.case, sweep.common + run.overrides,
                                 str(out / run.name), threads, pure=False, key=run.name)
                   for run in sweep.runs]
        wait(futures)
        done = {f.key: f.result() for f in futures if f.status == "finished"}
        failed = {f.key: str(f.exception()) for f in futures if f.status == "error"}
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    rows = [table_row(run, done.get(run.name), failed.get(run.name), out / run.name,
                      sweep.reference) for run in sweep.runs]
    add_sensitivity(rows, sweep, out)
    write_table(rows, out)
    return rows


def table_row(run: SweepRun, summary, error, run_dir: Path, reference) -> dict:
    row = {"run": run.name}
    case = load_case(str(run_dir / "case.toml")) if (run_dir / "case.toml").exists() else None
    for heading, key in TABLE_COLUMNS:
        section, name = key.split(".")
        row[heading] = getattr(getattr(case, section), name) if case else run.values.get(key)
    for key, value in run.values.items():
        row.setdefault(key, value)
    if summary is None:
        row.update(status=f"failed: {error}" if error else "not run")
        return row
    scour = summary.get("wall_jet", {})
    row.update(status=summary.get("status"), skipped=summary.get("skipped", False),
               scour_depth_final=scour.get("scour_depth_final"),
               scour_depth_peak=scour.get("scour_depth_peak"),
               hole_length_final=scour.get("hole_length_final"),
               wall_seconds=summary.get("wall_seconds"))
    if (run_dir / "series.csv").exists():
        row.update(series_figures(run_dir / "series.csv"))
    if reference is not None and (run_dir / "profiles.csv").exists():
        row["error_norm"] = profile_error_norm(run_dir, reference)
    return row


def series_figures(path: Path) -> dict:
    """D/L at DEPTH_TO_LENGTH_TIMES (the output nearest each time, within half an output
    interval; NaN where the run ended before) and the peak alpha_s over the run."""
    from ..io.series import read_series_columns

    cols = read_series_columns(path)
    time = [float(t) for t in cols["time"]]
    figures = {}
    if "depth_to_length" in cols and len(time) > 1:
        half_interval = 0.5 * (time[-1] - time[0]) / (len(time) - 1)
        for at in DEPTH_TO_LENGTH_TIMES:
            k = min(range(len(time)), key=lambda i: abs(time[i] - at))
            near = abs(time[k] - at) <= half_interval
            figures[f"D/L at {at:g} s"] = float(cols["depth_to_length"][k]) if near \
                else float("nan")
    if "max_sediment_fraction" in cols:
        figures["peak_alpha_s"] = max(float(a) for a in cols["max_sediment_fraction"])
    return figures


def final_bed(run_dir: Path):
    """The run's last bed profile as (x from the bed's start, z above the initial bed)."""
    from ..analysis.flume_gauges import read_profiles
    from ..case.flume_layout import FlumeLayout

    case = load_case(str(run_dir / "case.toml"))
    profiles = read_profiles(run_dir / "profiles.csv")
    times = sorted(profiles)
    x, z = profiles[times[-1]]
    return x - FlumeLayout(case).bed_start, z - profiles[times[0]][1]


def profile_error_norm(run_dir: Path, reference) -> float:
    """Eq. 38 for the run's last bed profile against the measured one."""
    from ..analysis.flume_gauges import relative_error_norm
    from .report_flume import read_reference_profile

    x, z = final_bed(run_dir)
    ref = read_reference_profile(reference)
    return relative_error_norm(ref[:, 0], ref[:, 1], x, z)


def add_sensitivity(rows: list[dict], sweep: Sweep, out: Path) -> None:
    """Eq. 38 of each run's final profile against the baseline run's, over all the baseline's
    profile bins (`sensitivity`: how far a parameter moves the bed; 0 for the baseline)."""
    from ..analysis.flume_gauges import relative_error_norm

    if not (out / sweep.baseline / "profiles.csv").exists():
        return
    x_base, z_base = final_bed(out / sweep.baseline)
    for row in rows:
        if (out / row["run"] / "profiles.csv").exists():
            x, z = final_bed(out / row["run"])
            row["sensitivity"] = relative_error_norm(x_base, z_base, x, z)


def write_table(rows: list[dict], out: Path) -> None:
    """sweep.csv and sweep.md (the paper's Table 2: case, alpha_s0, mu0, error norm, scour)."""
    keys = []
    for row in rows:
        keys += [k for k in row if k not in keys]
    with (out / "sweep.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=keys)
        writer.writeheader()
        writer.writerows(rows)
    shown = ["run", "alpha_s0", "mu0", "error_norm", "sensitivity", "scour_depth_peak",
             "scour_depth_final", "hole_length_final",
             *[f"D/L at {t:g} s" for t in DEPTH_TO_LENGTH_TIMES], "peak_alpha_s", "status"]
    shown = [k for k in shown if k in keys]
    lines = ["| " + " | ".join(shown) + " |", "|" + "---|" * len(shown)]
    for row in rows:
        cells = [f"{row.get(k):.4g}" if isinstance(row.get(k), float) else str(row.get(k, ""))
                 for k in shown]
        lines.append("| " + " | ".join(cells) + " |")
    (out / "sweep.md").write_text("\n".join(lines) + "\n")


def plot_sweep(sweep_dir: Path) -> list[Path]:
    """The sweep's figures: peak scour depth against alpha_s0 (the paper's Fig. 16), one curve
    per mu0; and every run's final bed profile (final_bed), the runs in the table's order."""
    from .plotting import plt, save_figure  # matplotlib is loaded only for a figure

    with (sweep_dir / "sweep.csv").open() as fh:
        rows = [r for r in csv.DictReader(fh) if r.get("scour_depth_peak")]
    out = sweep_dir / "report"
    out.mkdir(exist_ok=True)
    fig, ax = plt.subplots(figsize=(6, 4))
    for mu in sorted({float(r["mu0"]) for r in rows}):
        pts = sorted((float(r["alpha_s0"]), float(r["scour_depth_peak"])) for r in rows
                     if float(r["mu0"]) == mu)
        ax.plot(*zip(*pts), "o-", label=f"mu0 = {mu:g} Pa s")
    ax.set_xlabel("initial sediment volume fraction alpha_s0")
    ax.set_ylabel("peak scour depth [m]")
    ax.legend()
    figures = [save_figure(fig, out / "peak_scour_vs_alpha.png")]
    fig, ax = plt.subplots(figsize=(8, 4))
    colours = plt.cm.tab20(np.linspace(0.0, 1.0, max(len(rows), 1)))  # more runs than tab10
    for row, colour in zip(rows, colours):
        if (sweep_dir / row["run"] / "profiles.csv").exists():
            x, z = final_bed(sweep_dir / row["run"])
            label = (f"{row['run']} (alpha_s0 {float(row['alpha_s0']):g}, "
                     f"mu0 {float(row['mu0']):g})")
            ax.plot(x, 1e3 * z, color=colour, lw=1.0, label=label)
    ax.set_xlabel("x from the bed's upstream edge [m]")
    ax.set_ylabel("final bed elevation - initial [mm]")
    ax.legend(fontsize=7)
    figures.append(save_figure(fig, out / "final_profiles.png"))
    return figures

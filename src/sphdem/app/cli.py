"""Command line: sphdem run | cases | keys | report | sweep | bench."""
import argparse
import sys
from pathlib import Path

from ..case.schema import CaseError, builtin_case_names, load_case, read_toml


def _cmd_run(args) -> int:
    from ..runner import RunDirectoryError, run_case
    from ..step import InstabilityError

    try:
        case = load_case(args.case, args.set) if args.case else None
        out = Path(args.out or f"runs/{case.case.name if case else 'run'}")
        summary = run_case(case, out, overwrite=args.overwrite, restart=args.restart,
                           progress=not args.quiet, overrides=args.set or [])
    except (CaseError, RunDirectoryError) as err:
        print(f"sphdem: {err}", file=sys.stderr)
        return 2
    except InstabilityError as err:
        print(f"sphdem: the run became unstable and stopped:\n{err}", file=sys.stderr)
        return 3
    print(f"{summary['case']}: {summary['status']} at t = {summary['time']:.4g} s after "
          f"{summary['steps']} steps in {summary['wall_seconds']:.1f} s "
          f"({_throughput(summary)}); results in {out}")
    return 0 if summary["status"] in ("completed", "warning", "stopped at time.max_steps") \
        else 130


def _throughput(summary: dict) -> str:
    if summary.get("particle_steps_per_second") is not None:
        return f"{summary['particle_steps_per_second'] / 1e6:.2f} M particle-steps/s"
    return f"{summary.get('grain_steps_per_second', 0.0) / 1e6:.2f} M grain-steps/s"


def _cmd_cases(args) -> int:
    for name in builtin_case_names():
        data = read_toml(name)
        print(f"{name:24s} {data.get('case', {}).get('description', '')}")
    return 0


def _cmd_keys(args) -> int:
    from ..case.keys import key_rows
    from ..case.schema import Case

    try:
        rows = key_rows(Case, args.section)
    except KeyError as err:
        print(f"sphdem keys: {err.args[0]}", file=sys.stderr)
        return 2
    width = max(len(r.key) for r in rows)
    for r in rows:
        unit = f" [{r.unit}]" if r.unit else ""
        print(f"{r.key:{width}s}  {r.kind_of_value}{unit}, default {r.default}")
        if r.description:
            print(f"{'':{width}s}    {r.description}")
    return 0


def _cmd_report(args) -> int:
    from .report import make_report

    try:
        figures = make_report(Path(args.dir), reference=args.reference, compare=args.compare)
    except FileNotFoundError as err:
        print(f"sphdem: {err}", file=sys.stderr)
        return 2
    for f in figures:
        print(f)
    return 0


def _cmd_bench(args) -> int:
    from .bench_plot import merged_results, plot_scaling, write_results

    results = []
    if args.suite in ("sph", "all"):
        from .bench import run_benchmarks

        results += run_benchmarks(quick=args.quick, only=args.only, extra=args.set)
    if args.suite in ("dem", "all"):
        from .bench_dem import run_dem_benchmarks

        results += run_dem_benchmarks(quick=args.quick, only=args.only, extra=args.set)
    if args.suite in ("coupled", "all"):
        from .bench_coupled import run_coupled_benchmarks

        results += run_coupled_benchmarks(quick=args.quick, only=args.only,
                                          checkpoint=args.checkpoint)
    if args.json:
        if args.merge:
            results = merged_results(results, Path(args.json))
        write_results(results, Path(args.json))
        print(f"results: {args.json}")
    if args.plot:
        print(f"plot: {plot_scaling(results, Path(args.plot))}")
    return 0


def _cmd_sweep(args) -> int:
    from .sweep import read_sweep, run_sweep

    try:
        sweep = read_sweep(args.sweep)
    except CaseError as err:
        print(f"sphdem: {err}", file=sys.stderr)
        return 2
    if args.workers:
        sweep.workers = args.workers
    out = Path(args.out or f"runs/{sweep.name}")
    rows = run_sweep(sweep, out, scheduler=args.scheduler)
    failed = [r["run"] for r in rows if r.get("status") not in ("completed", "warning")]
    print(f"sweep {sweep.name}: {len(rows) - len(failed)} of {len(rows)} runs completed "
          f"({sum(bool(r.get('skipped')) for r in rows)} already were); table in "
          f"{out / 'sweep.md'}")
    if failed:
        print(f"sphdem: runs not completed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sphdem", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a built-in case or a TOML case file")
    run.add_argument("case", nargs="?", help="built-in case name or .toml file "
                     "(may be left out with --restart)")
    run.add_argument("--out", help="run directory (default runs/<case name>)")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a case key, e.g. --set sph.dx=0.01 (repeatable)")
    run.add_argument("--restart", action="store_true", help="continue from the last checkpoint")
    run.add_argument("--overwrite", action="store_true", help="replace a non-empty run directory")
    run.add_argument("--quiet", action="store_true", help="no progress display")
    run.set_defaults(func=_cmd_run)
    cases = sub.add_parser("cases", help="list the built-in cases")
    cases.set_defaults(func=_cmd_cases)
    keys = sub.add_parser("keys", help="every case key with its unit, default and meaning")
    keys.add_argument("section", nargs="?", help="only this section, e.g. sph or coupling")
    keys.set_defaults(func=_cmd_keys)
    report = sub.add_parser("report", help="plot the results of a run directory")
    report.add_argument("dir")
    report.add_argument("--reference", help="measured profile CSV (x,z) to compare against")
    report.add_argument("--compare", action="append", default=[], metavar="DIR",
                        help="another wall-jet run whose scour depth D(t) goes on "
                             "scour_compare.png with this run's (repeatable)")
    report.set_defaults(func=_cmd_report)
    bench = sub.add_parser("bench", help="throughput benchmarks")
    bench.add_argument("suite", nargs="?", default="sph", choices=["sph", "dem", "coupled", "all"])
    bench.add_argument("--quick", action="store_true", help="small sizes, for a smoke check")
    bench.add_argument("--only", help="run only the cases whose label contains this")
    bench.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                       help="a case key for every case of the sph and dem suites, e.g. "
                            "run.backend=cuda (which adds the 1M-particle 3D block and the "
                            "1M-grain 3D bed)")
    bench.add_argument("--json", help="write every result to this JSON file")
    bench.add_argument("--plot", help="write the plot of the cost against N to this PNG file")
    bench.add_argument("--merge", action="store_true",
                       help="with --json: keep the file's other results, replace the cases run "
                       "again (the plot then shows them all)")
    bench.add_argument("--checkpoint", help="coupled suite: time the wall jet from this "
                       "checkpoint of a wall-jet run (the eroding bed)")
    bench.set_defaults(func=_cmd_bench)
    sweep = sub.add_parser("sweep", help="run a parameter sweep")
    sweep.add_argument("sweep", help="sweep file (TOML), e.g. cases/table2.toml")
    sweep.add_argument("--out", help="directory of the runs and the table (default "
                       "runs/<sweep name>)")
    sweep.add_argument("--scheduler", help="address of a running Dask scheduler "
                       "(default: a local cluster)")
    sweep.add_argument("--workers", type=int, help="local cluster size (overrides the file)")
    sweep.set_defaults(func=_cmd_sweep)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    if args.command == "run" and not args.case and not args.restart:
        print("sphdem run: give a CASE (see `sphdem cases`), or --restart with --out", file=sys.stderr)
        return 2
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())

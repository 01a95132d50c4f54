"""Start-up cost (docs/performance.md): one short run of a case with an empty Numba cache (the
first run on a fresh machine: compile + run), then the same run again with that cache (every
later run). Prints both wall times and their difference, the JIT compile time. An untimed run
with the usual cache goes first, so that a bed the case needs is deposited and cached before.

    python benchmarks/startup.py [CASE] [--set KEY=VALUE ...]
    (default: the coarse wall jet for one output interval of 0.005 s)
"""
import os
import subprocess
import sys
import tempfile
import time

DEFAULT = ["wall-jet", "--set", 'case.preset="coarse"', "--set", "time.end=0.005",
           "--set", "time.output_interval=0.005"]


def timed_run(args, cache_dir, out_dir) -> float:
    env = dict(os.environ)
    if cache_dir:
        env["NUMBA_CACHE_DIR"] = cache_dir
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "sphdem.app.cli", "run", *args, "--out", out_dir,
                    "--overwrite", "--quiet"], env=env, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


if __name__ == "__main__":
    args = sys.argv[1:] or DEFAULT
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
        usual = os.environ.get("NUMBA_CACHE_DIR", "")
        timed_run(args, usual, os.path.join(out, "bed"))  # deposits and caches the bed
        first = timed_run(args, cache, os.path.join(out, "first"))
        second = timed_run(args, cache, os.path.join(out, "second"))
    print(f"first run (empty Numba cache): {first:.1f} s; second run (cached): {second:.1f} s; "
          f"JIT compile about {first - second:.1f} s")

#!/usr/bin/env bash
# Calls on a GPU machine (the `device` tool: 15 minutes in all, at most 600 s a call), issue 22
# item 3. Results go under $OUT (or ./gpu-out).
#   bash benchmarks/gpu_session.sh [speed]  the CUDA backend's tests on the device, then the fluid
#                                           and the grain benchmarks on the CPU and on the GPU
#   bash benchmarks/gpu_session.sh flume    a short 3D wall jet (coarse-3d, 5 ms) on both
#                                           backends, compared column by column
#                                           (benchmarks/compare_runs.py); it needs the flume's
#                                           bed carried like the tile below (deposit it here
#                                           with a short coarse-3d run first: about 25 minutes)
# A second call on the still-warm machine reuses the first one's environment.
#
# The grain benchmark tiles a deposited 3D bed; deposit it here first and carry it, so the call
# does not spend minutes settling it:
#   sphdem bench dem --quick --only bed-3d-11k          # deposits and caches the 3D tile
#   mkdir -p out/beds && cp ~/.cache/sphdem/beds/*.h5 out/beds/
#   run(command="bash benchmarks/gpu_session.sh", carry=["out/beds"], timeout_s=600)
# Each step has its own time limit; together they stay under the 600 s of a call.
set -uo pipefail
stage="${1:-speed}"
out="${OUT:-gpu-out}"
mkdir -p "$out"
export SPHDEM_CACHE_DIR="$PWD/out/beds"
if [ ! -x /tmp/gpu-venv/bin/sphdem ]; then
  python3 -m venv /tmp/gpu-venv && . /tmp/gpu-venv/bin/activate
  pip install --quiet '.[test,cuda]' 2>&1 | tail -3
fi
. /tmp/gpu-venv/bin/activate
nvidia-smi > "$out/nvidia-smi.txt" 2>&1
if [ "$stage" = flume ]; then
  flume=(--set case.preset=coarse-3d --set time.end=0.005 --set time.output_interval=0.0005
         --set output.progress=false)
  timeout 200 sphdem run wall-jet "${flume[@]}" --out "$out/flume_cpu" > "$out/flume_cpu.txt" 2>&1
  NUMBA_ENABLE_CUDASIM=0 timeout 200 sphdem run wall-jet "${flume[@]}" --set run.backend=cuda \
      --out "$out/flume_cuda" > "$out/flume_cuda.txt" 2>&1
  python benchmarks/compare_runs.py "$out/flume_cpu" "$out/flume_cuda" > "$out/flume_compare.txt" 2>&1
  tail -n 4 "$out"/flume_*.txt
  exit 0
fi
# the kernels against the CPU loops, on the device (not the simulator); the PTX check is left
# out (the device compiles every kernel anyway)
NUMBA_ENABLE_CUDASIM=0 timeout 150 pytest -q -p no:cacheprovider -k "not compiles_for_the_h100" \
    tests/unit/test_cuda_backend.py tests/unit/test_cuda_grains.py > "$out/tests.txt" 2>&1
echo "tests rc $?" >> "$out/tests.txt"
# the same benchmark cases on both backends, one after the other
timeout 60 sphdem bench sph --only block-3d-100k --json "$out/sph_cpu.json" \
    > "$out/bench_sph_cpu.txt" 2>&1
NUMBA_ENABLE_CUDASIM=0 timeout 100 sphdem bench sph --only block-3d --set run.backend=cuda \
    --json "$out/sph_cuda.json" > "$out/bench_sph_cuda.txt" 2>&1
timeout 60 sphdem bench dem --only bed-3d-198k --json "$out/dem_cpu.json" \
    > "$out/bench_dem_cpu.txt" 2>&1
for size in 198k 1m; do  # the CPU's size (the ratio), then the goal's
  NUMBA_ENABLE_CUDASIM=0 timeout 70 sphdem bench dem --only "bed-3d-$size" --set run.backend=cuda \
      --json "$out/dem_cuda_$size.json" > "$out/bench_dem_cuda_$size.txt" 2>&1
done
tail -n 4 "$out"/*.txt

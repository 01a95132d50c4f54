#!/usr/bin/env bash
# One call on a GPU machine (the `device` tool: 15 minutes in all, at most 600 s a call): the
# CUDA backend's tests on the device, then the fluid and the grain benchmarks on the CPU and on
# the GPU in the same call (issue 22, item 3). Results go under $OUT (or ./gpu-out).
#
# The grain benchmark tiles a deposited 3D bed; deposit it here first and carry it, so the call
# does not spend minutes settling it:
#   sphdem bench dem --quick --only bed-3d-11k          # deposits and caches the 3D tile
#   mkdir -p out/beds && cp ~/.cache/sphdem/beds/*.h5 out/beds/
#   run(command="bash benchmarks/gpu_session.sh", carry=["out/beds"], timeout_s=600)
# Each step has its own time limit; together they stay under the 600 s of a call.
set -uo pipefail
out="${OUT:-gpu-out}"
mkdir -p "$out"
export SPHDEM_CACHE_DIR="$PWD/out/beds"
python3 -m venv /tmp/gpu-venv && . /tmp/gpu-venv/bin/activate
pip install --quiet '.[test,cuda]' 2>&1 | tail -3
nvidia-smi > "$out/nvidia-smi.txt" 2>&1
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

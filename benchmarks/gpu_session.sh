#!/usr/bin/env bash
# One call on a GPU machine (the `device` tool: 15 minutes in all): the CUDA backend's tests on
# the device, then the fluid benchmark on the CPU and on the GPU in the same call (issue 22,
# item 3). Results go under $OUT (or ./gpu-out). Usage: bash benchmarks/gpu_session.sh
set -uo pipefail
out="${OUT:-gpu-out}"
mkdir -p "$out"
python3 -m venv /tmp/gpu-venv && . /tmp/gpu-venv/bin/activate
pip install --quiet '.[test,cuda]' 2>&1 | tail -3
nvidia-smi > "$out/nvidia-smi.txt" 2>&1
# the kernels against the CPU loops, on the device (not the simulator)
NUMBA_ENABLE_CUDASIM=0 timeout 240 pytest -q -p no:cacheprovider tests/unit/test_cuda_backend.py \
    > "$out/tests.txt" 2>&1
echo "tests rc $?" >> "$out/tests.txt"
# the same benchmark cases on both backends, one after the other
timeout 120 sphdem bench sph --only block-3d-100k --json "$out/cpu.json" > "$out/bench_cpu.txt" 2>&1
NUMBA_ENABLE_CUDASIM=0 timeout 300 sphdem bench sph --only block-3d --set run.backend=cuda \
    --json "$out/cuda.json" > "$out/bench_cuda.txt" 2>&1
tail -n 3 "$out"/*.txt

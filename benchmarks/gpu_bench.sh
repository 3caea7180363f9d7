#!/usr/bin/env bash
# The first GPU call: the pins import on the GPU image; batched MJX physics and closed-loop
# rollouts versus batch size with MuJoCo C on the host cores; SA iterations of the paper's config
# versus population; a run stopped and resumed on the GPU against the same run uninterrupted;
# peak GPU memory. Each part writes to $OUT as it goes.
# Run on the device machine from the repo root after installing the wheels (see BENCHMARKS.md).
# BENCH_TIMEOUT, SA_TIMEOUT, DET_TIMEOUT (seconds), SA_POPS and DET_POP trim it to a shorter call.
set -uo pipefail
export XLA_PYTHON_CLIENT_PREALLOCATE=false PYTHONUNBUFFERED=1
out=${OUT:-/tmp}
python3 -c "import jax, mujoco, optax, orbax.checkpoint, yaml, tqdm; from mujoco import mjx; print('jax', jax.__version__, jax.devices(), 'mujoco', mujoco.__version__)" || exit 1
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader
. benchmarks/gpu_peak.sh && watch_peak "$out/peak_mib.txt"
timeout "${BENCH_TIMEOUT:-220}" python3 -m mjx_infant.cli bench --batch 1024 8192 32768 --closed-loop 1024 8192 32768 --steps 200 --repeats 2 \
  --c-batch 1024 4096 --append "$out/bench_gpu.md"
echo "peak GPU memory after bench: $(cat $out/peak_mib.txt) MiB" | tee -a "$out/bench_gpu.md"
timeout "${SA_TIMEOUT:-170}" python3 benchmarks/sa_bench.py --population ${SA_POPS:-4096 1024} --chunk 1 --repeats 1 --out "$out/sa_gpu.md"
echo "peak GPU memory after SA: $(cat $out/peak_mib.txt) MiB" | tee -a "$out/sa_gpu.md"
DET_STEP_TIMEOUT=$(( ${DET_TIMEOUT:-140} / 3 )) bash benchmarks/gpu_resume.sh
kill $peak_pid

#!/usr/bin/env bash
# All GPU measurements in one call: the pins import on the GPU image, then
# batched MJX physics and closed-loop rollouts versus batch size, and MuJoCo C on the host cores.
# Run on the device machine from the repo root after installing the wheels (see BENCHMARKS.md).
set -euo pipefail
export XLA_PYTHON_CLIENT_PREALLOCATE=false PYTHONUNBUFFERED=1
out=${OUT:-/tmp}
python3 -c "import jax, mujoco, optax, orbax.checkpoint, yaml; from mujoco import mjx; print('jax', jax.__version__, jax.devices(), 'mujoco', mujoco.__version__)"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader
python3 -m mjx_infant.cli bench --batch 1024 4096 16384 32768 --closed-loop 1024 4096 16384 --steps 200 --repeats 2 \
  --c-batch 1024 4096 --append "$out/bench_gpu.md" &
pid=$!
peak=0
while kill -0 $pid 2>/dev/null; do
  m=$(nvidia-smi --query-gpu=memory.used --format=csv,noheader,nounits | head -1); [ "$m" -gt "$peak" ] && peak=$m; sleep 1
done
wait $pid
echo "peak GPU memory used: ${peak} MiB" | tee -a "$out/bench_gpu.md"

#!/usr/bin/env bash
# MJX's two backends on one card: the JAX backend (the default) against MuJoCo Warp
# (`sim.impl=warp`), for issue 4's target (one SA iteration of 4096 chains x 3 s within 5 s).
# The JAX backend's solver works on every allocated row of every world (16 contacts x 4 edges +
# 28 limits); Warp's works on the active rows and stops once every world has converged.
#   WARP_PARTS="a b" bash benchmarks/gpu_warp.sh [jax|warp|all]
# WARP_PARTS: pieces of a warp-lang tarball (xz) to unpack into /tmp/site first (the wheel, 150 MB,
# is larger than what one device call carries; benchmarks/warp_pieces.sh makes the pieces).
# "jax" runs only the JAX rows, "warp" only the Warp rows, "all" (the default) both; BIG=1 adds
# Warp at 16384 chains. STEP_TIMEOUT bounds each
# process; results land in $OUT.
set -uo pipefail
export XLA_PYTHON_CLIENT_PREALLOCATE=false PYTHONUNBUFFERED=1
out=${OUT:-/tmp}; t=${STEP_TIMEOUT:-240}; which=${1:-all}
if [ -n "${WARP_PARTS:-}" ]; then
  mkdir -p /tmp/site && cat $WARP_PARTS | xz -dc | tar -x -C /tmp/site || { echo "gpu_warp: unpacking warp failed"; exit 1; }
fi
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee -a "$out/card.txt"
sa() {  # sa LABEL POPULATION [--set KEY=VALUE ...]
  echo "### $1" >> "$out/sa_backend.md"; local p=$2; shift 2
  timeout "$t" python3 benchmarks/sa_bench.py --population "$p" --chunk 1 --repeats 1 "$@" \
    --out "$out/sa_backend.md" | tail -1
}
bench() {  # bench IMPL: bare physics and the closed loop, 200 steps, 4096 worlds
  timeout "$t" python3 -m mjx_infant.cli bench --batch 4096 --closed-loop 4096 --steps 200 --repeats 2 --c-threads 0 \
    --set sim.impl="$1" --append "$out/bench_backend.md" | tail -3
}
# Warp first (the new figure, if the call is cut short), then the JAX baseline on the same card.
if [ "$which" != jax ]; then
  python3 -c "import warp; print('warp', warp.__version__)" | tee -a "$out/card.txt" || exit 1
  sa "Warp backend" 4096 --set sim.impl=warp
fi
if [ "$which" != warp ]; then  # the JAX backend's physics-only rows are in BENCHMARKS.md already
  sa "JAX backend (default)" 4096
fi
if [ "$which" != jax ]; then
  bench warp
  [ "${BIG:-0}" = 1 ] && sa "Warp backend" 16384 --set sim.impl=warp
fi
nvidia-smi --query-gpu=memory.used --format=csv,noheader | sed 's/^/GPU memory in use at the end: /' | tee -a "$out/card.txt"

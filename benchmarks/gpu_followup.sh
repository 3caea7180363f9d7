#!/usr/bin/env bash
# The GPU follow-up to gpu_bench.sh and gpu_scale.sh, which measured one SA iteration of 4096
# chains x 3 s at 7.4 s (issue 4's target: 5 s) and a GPU resume whose metrics differ.
# 1. The package's own choice of MUJOCO_GL on an image without libEGL.
# 2. What the physics options cost: SA iterations at 4096 chains with the solver of the earlier
#    GPU figures (Newton 4 / line search 8, rerun on this card as the baseline), today's default
#    (4 / 4), 2 line-search iterations (below chaos in benchmarks/solver_fidelity.py), and XLA's
#    Triton GEMMs, which leave the model alone. MJX runs its line search as a scan of ls_iterations
#    conds, which vmap turns into selects: every chain pays for all of them in each Newton
#    iteration, converged or not. (Run on an H200 on 2026-12-15, with an unrolled inner loop as a
#    fifth variant that gained nothing: BENCHMARKS.md.)
# 3. Is the resume difference the card's run-to-run variation or the resume? compare_runs.py names
#    the first differing iteration: before 10, the stopped run's uninterrupted part already
#    differs. Then the same with XLA's deterministic scatter/reductions.
# RESUME_CHECKS=0 leaves out part 3. STEP_TIMEOUT bounds each of its ten processes (four SA
# variants, six develops); results land in $OUT as each step ends.
set -uo pipefail
export XLA_PYTHON_CLIENT_PREALLOCATE=false PYTHONUNBUFFERED=1
out=${OUT:-/tmp}; t=${STEP_TIMEOUT:-60}
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$out/card.txt"
env -u MUJOCO_GL python3 -c "import mjx_infant, os; print('MUJOCO_GL chosen by the package:', os.environ['MUJOCO_GL'])" \
  | tee "$out/egl.txt"
sa() {  # sa LABEL [--set KEY=VALUE ...]: one SA iteration of 4096 chains, timed; XLA_FLAGS from the caller
  echo "### $1 (XLA_FLAGS=${XLA_FLAGS:-})" >> "$out/sa_physics.md"; shift
  timeout $((t + 15)) python3 benchmarks/sa_bench.py --population 4096 --chunk 1 --repeats 1 "$@" \
    --out "$out/sa_physics.md" | tail -1
}
# The default first: it answers issue 4's target if the call is cut short.
sa "default"
sa "baseline: the earlier figures' solver" --set sim.ls_iterations=8
sa "line search 2" --set sim.ls_iterations=2
XLA_FLAGS=--xla_gpu_triton_gemm_any=true sa "Triton GEMMs"
nvidia-smi --query-gpu=memory.used --format=csv,noheader | sed 's/^/GPU memory in use after the SA variants: /' | tee -a "$out/sa_physics.md"
[ "${RESUME_CHECKS:-1}" = 1 ] || exit 0
DET_STEP_TIMEOUT=$t bash benchmarks/gpu_resume.sh
DET_TAG=deterministic XLA_FLAGS=--xla_gpu_exclude_nondeterministic_ops=true DET_STEP_TIMEOUT=$t bash benchmarks/gpu_resume.sh

#!/usr/bin/env bash
# The third GPU call, after the first two (gpu_bench.sh, gpu_scale.sh) measured a GPU resume whose
# metrics differ and one SA iteration of 4096 chains x 3 s at 7.4 s (issue 4's target: 5 s).
# 1. Is the difference the card's run-to-run variation or the resume? compare_runs.py names the
#    first differing iteration: before 10, the stopped run's first, uninterrupted part already
#    differs. Then the same with XLA's deterministic scatter/reductions.
# 2. What the solver's iteration counts cost: SA iterations at 4096 chains with fewer Newton and
#    line-search iterations (a fidelity trade; the MJX-vs-C test decides whether one is usable).
# STEP_TIMEOUT bounds each of its seven processes, so the call stays under 7 x STEP_TIMEOUT + 15 s.
set -uo pipefail
export XLA_PYTHON_CLIENT_PREALLOCATE=false PYTHONUNBUFFERED=1
out=${OUT:-/tmp}; t=${STEP_TIMEOUT:-60}
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$out/card.txt"
DET_STEP_TIMEOUT=$t bash benchmarks/gpu_resume.sh
timeout $((t + 15)) python3 benchmarks/sa_bench.py --population 4096 --chunk 1 --repeats 1 \
  --set sim.solver_iterations=2 --set sim.ls_iterations=4 --out "$out/sa_solver.md" | tail -1
DET_TAG=deterministic XLA_FLAGS=--xla_gpu_exclude_nondeterministic_ops=true DET_STEP_TIMEOUT=$t bash benchmarks/gpu_resume.sh

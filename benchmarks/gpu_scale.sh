#!/usr/bin/env bash
# The second GPU call (issue 6): SA iterations of configs/paper.yaml at the population sizes the
# first call (gpu_bench.sh) does not cover, and `mjx-infant develop configs/paper.yaml` for one
# chunk, twice on one compilation cache (cold, then warm start-up), with peak GPU memory.
# Run on the device machine from the repo root after installing the wheels (see BENCHMARKS.md).
set -uo pipefail
export XLA_PYTHON_CLIENT_PREALLOCATE=false PYTHONUNBUFFERED=1
out=${OUT:-/tmp}
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$out/card.txt"
. benchmarks/gpu_peak.sh && watch_peak "$out/peak_mib.txt"
for start in cold warm; do
  t0=$(date +%s.%N)
  timeout 170 python3 -m mjx_infant.cli develop configs/paper.yaml --run-dir /tmp/paper-$start --max-iterations 10 \
    --set run.compile_cache=/tmp/paper-cache 2>&1 | tr '\r' '\n' | tail -3
  t1=$(date +%s.%N)
  echo "| $start | $(python3 -c "print(f'{$t1 - $t0:.1f}')") | $(python3 -c "import json; s=json.load(open('/tmp/paper-$start/summary.json')); print(s['iterations_done'], '|', round(s['wall_seconds'], 1))") |" | tee -a "$out/paper_startup.md"
done
echo "peak GPU memory after develop: $(cat $out/peak_mib.txt) MiB" | tee -a "$out/paper_startup.md"
timeout 330 python3 benchmarks/sa_bench.py --population 256 16384 32768 --chunk 1 --repeats 1 --out "$out/sa_scale.md"
echo "peak GPU memory after SA scale: $(cat $out/peak_mib.txt) MiB" | tee -a "$out/sa_scale.md"
kill $peak_pid

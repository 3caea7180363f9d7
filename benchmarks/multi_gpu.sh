#!/usr/bin/env bash
# Issue 7 (needs a machine with several GPUs): SA iterations of configs/paper.yaml with the chains
# sharded over 1, 2, 4 (and 8) GPUs, at a fixed population per GPU (weak scaling, PER_GPU) and at a
# fixed total (strong scaling, TOTAL); then the same seed's first 10 iterations on 1 GPU and on all
# of them, compared. NCCL's NVLink multicast stays off (it can take shared GPUs out of service).
# Run on the device machine from the repo root after installing the wheels (see BENCHMARKS.md).
set -uo pipefail
export XLA_PYTHON_CLIENT_PREALLOCATE=false PYTHONUNBUFFERED=1 NCCL_NVLS_ENABLE=0
out=${OUT:-/tmp}
n=$(nvidia-smi -L | wc -l)
per_gpu=${PER_GPU:-4096}
total=${TOTAL:-16384}
nvidia-smi --query-gpu=name,memory.total --format=csv,noheader | tee "$out/cards.txt"
for g in 1 2 4 8; do
  [ "$g" -le "$n" ] || break
  devs=$(seq -s, 0 $((g - 1)))
  CUDA_VISIBLE_DEVICES=$devs timeout 240 python3 benchmarks/sa_bench.py --population $((per_gpu * g)) \
    --chunk 1 --repeats 2 --out "$out/weak.md"
  CUDA_VISIBLE_DEVICES=$devs timeout 240 python3 benchmarks/sa_bench.py --population "$total" \
    --chunk 1 --repeats 2 --out "$out/strong.md"
done
all=$(seq -s, 0 $((n - 1)))
for devs in 0 "$all"; do
  CUDA_VISIBLE_DEVICES=$devs timeout 300 python3 -m mjx_infant.cli develop configs/paper.yaml \
    --run-dir "/tmp/same-seed-${devs//,/}" --max-iterations 10 --set anneal.population="$total" > /dev/null 2>&1
done
python3 - "$out" "/tmp/same-seed-0" "/tmp/same-seed-${all//,/}" <<'PY' | tee "$out/same_seed.md"
import json, sys
a, b = ([json.loads(l) for l in open(f"{d}/metrics.jsonl")] for d in sys.argv[2:])
same = sum(x["acceptance"] == y["acceptance"] for x, y in zip(a, b))
rel = max(abs(x["best_U"] - y["best_U"]) / max(abs(y["best_U"]), 1e-9) for x, y in zip(a, b))
print(f"1 GPU vs all: {same}/{len(a)} iterations with the same acceptance rate; max relative best-U difference {rel:.2e}")
PY

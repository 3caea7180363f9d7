#!/usr/bin/env bash
# Resume on the GPU: configs/quick.yaml at DET_POP chains, run uninterrupted (a), stopped at
# iteration 10 and resumed (b), and with DET_REPEAT=1 uninterrupted again (c); compare_runs.py says
# what differs (a vs b: the resume; a vs c: the card's own run-to-run variation). DET_TAG names
# the variant in the report (the caller sets e.g. XLA_FLAGS); each step gets DET_STEP_TIMEOUT s.
set -uo pipefail
out=${OUT:-/tmp}; tag=${DET_TAG:-default}; t=${DET_STEP_TIMEOUT:-70}
q=(configs/quick.yaml --set anneal.population=${DET_POP:-256} --set run.compile_cache=/tmp/quick-cache-$tag)
dev() { timeout "$t" python3 -m mjx_infant.cli "$@" >/dev/null 2>&1; }
rm -rf /tmp/det-$tag-{a,b,c}
echo "### quick.yaml, ${DET_POP:-256} chains, $tag (XLA_FLAGS=${XLA_FLAGS:-})" | tee -a "$out/resume_gpu.md"
if dev develop "${q[@]}" --run-dir /tmp/det-$tag-a && dev develop "${q[@]}" --run-dir /tmp/det-$tag-b --max-iterations 10 \
    && dev resume /tmp/det-$tag-b; then
  python3 benchmarks/compare_runs.py /tmp/det-$tag-a /tmp/det-$tag-b --label "uninterrupted vs stopped at 10 and resumed" | tee -a "$out/resume_gpu.md"
else
  echo "resume check did not finish" | tee -a "$out/resume_gpu.md"
fi
if [ "${DET_REPEAT:-0}" = 1 ] && dev develop "${q[@]}" --run-dir /tmp/det-$tag-c; then
  python3 benchmarks/compare_runs.py /tmp/det-$tag-a /tmp/det-$tag-c --label "uninterrupted vs uninterrupted again" | tee -a "$out/resume_gpu.md"
fi

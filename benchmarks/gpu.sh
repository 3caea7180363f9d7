#!/usr/bin/env bash
# GPU measurements of mjx_infant. Run from the repository root on the GPU machine:
#
#   OUT=DIR bash benchmarks/gpu.sh MODE [--set KEY=VALUE ...]
#
# Every mode writes into $OUT (default ./out): card.txt (date and card, from nvidia-smi),
# peak_mib.txt (the peak of the cards' memory.used, polled once a second) and its markdown tables,
# appended as each step ends, so a call cut short keeps what it measured. The --set arguments are
# config overrides for every bench, develop and benchmark script the mode runs (not for resume,
# which reads the run's own config). docs/benchmarks.md has the results and the set-up.
#
# Modes, and what they write into $OUT:
#   bench     MJX physics and the closed loop at $BATCH worlds, MuJoCo C on the host at $C_BATCH
#             (mjx-infant bench)                                                  bench_gpu.md
#   sa        SA iterations of configs/paper.yaml at $POPS chains (default 4096 1024)     sa_gpu.md
#   scale     the same at $POPS (default 256 16384 32768)                                 sa_scale.md
#   solver    SA at 4096 chains: the default, line search 8, line search 2, Triton GEMMs sa_solver.md
#   startup   develop configs/paper.yaml --max-iterations 10, twice on one compile cache
#             (cold, then warm)                                                           startup.md
#   paper     develop configs/paper.yaml for $SEGMENT_S s (default 450), then SIGTERM
#                                                       paper.md, paper_log.txt, paper_summary.json
#   resume    configs/quick.yaml at $DET_POP chains (default 256): uninterrupted against
#             stopped at 10 and resumed, for each of $RESUME_VARIANTS (default
#             "default deterministic": XLA as is, then --xla_gpu_deterministic_ops);
#             REPEAT=1 adds a second uninterrupted run                                    resume_gpu.md
#   warp      each of $BACKENDS (default "warp jax"): SA at 4096 chains, then bench at
#             4096 worlds; BIG=1 adds Warp SA at 16384                      sa_backend.md, bench_backend.md
#   fidelity  benchmarks/solver_fidelity.py on the card ($SETS sets, default 48; $ONLY filters
#             the variants; $INITIAL draws them around a parameter file), then
#             benchmarks/backend_vs_c.py for $C_STEPS steps (default 1500; 0 skips it; needs
#             warp-lang)                                                      fidelity.md, backend_vs_c.md
#   multi     SA over 1, 2, 4, 8 GPUs at $PER_GPU chains per GPU (weak, default 4096) and
#             $TOTAL chains (strong, default 16384); then 10 iterations of one seed on GPU 0
#             and on all GPUs, compared                                 weak.md, strong.md, same_seed.md
#
# Environment: STEP_TIMEOUT (seconds per process; each mode has a default), WORK (run folders and
# compile caches, default /tmp/mjx-infant-gpu), WARP_PARTS (pieces of an xz tarball of warp-lang,
# unpacked into /tmp/site first), XLA_FLAGS (passed through).
set -uo pipefail

usage() { sed -n '2,/^set -uo/p' "$0" | grep '^#' | sed 's/^# \{0,1\}//'; }
mode=${1:-}
case $mode in
  ""|-h|--help) usage; exit 0 ;;
  bench|sa|scale|solver|startup|paper|resume|warp|fidelity|multi) ;;
  *) echo "gpu.sh: unknown mode '$mode'; run it without arguments for the list" >&2; exit 2 ;;
esac
shift
sets=("$@")
for ((i = 0; i < ${#sets[@]}; i += 2)); do
  if [ "${sets[i]}" != --set ] || [ $((i + 1)) -ge ${#sets[@]} ]; then
    echo "gpu.sh: after the mode, only --set KEY=VALUE pairs (got: $*)" >&2
    exit 2
  fi
done

export XLA_PYTHON_CLIENT_PREALLOCATE=false PYTHONUNBUFFERED=1
out=${OUT:-./out}
work=${WORK:-/tmp/mjx-infant-gpu}
mkdir -p "$out" "$work"

if [ -n "${WARP_PARTS:-}" ]; then
  mkdir -p /tmp/site
  # shellcheck disable=SC2086  # WARP_PARTS is a list of files
  cat $WARP_PARTS | xz -dc | tar -x -C /tmp/site || { echo "gpu.sh: unpacking WARP_PARTS failed" >&2; exit 1; }
  export PYTHONPATH=/tmp/site${PYTHONPATH:+:$PYTHONPATH}
fi

{ date -u '+%F %T UTC'; nvidia-smi --query-gpu=name,memory.total --format=csv; } | tee -a "$out/card.txt"

# The peak of memory.used over all cards, in MiB, kept in peak_mib.txt until the script exits.
peak_file=$out/peak_mib.txt
echo 0 > "$peak_file"
( peak=0
  while sleep 1; do
    m=$(nvidia-smi --query-gpu=memory.used --format=csv,noheader,nounits | sort -n | tail -1)
    if [ -n "$m" ] && [ "$m" -gt "$peak" ]; then peak=$m; echo "$peak" > "$peak_file"; fi
  done ) &
peak_pid=$!
trap 'kill "$peak_pid" 2>/dev/null' EXIT
peak() { echo "peak GPU memory: $(cat "$peak_file") MiB" | tee -a "$out/$1"; }

# Helpers. $t is the current mode's per-process time limit.
cli() { timeout -k 10 "$t" python3 -m mjx_infant.cli "$@"; }
sa() {  # sa FILE ARGS...: benchmarks/sa_bench.py (configs/paper.yaml), its table appended to $out/FILE
  local file=$1; shift
  timeout -k 10 "$t" python3 benchmarks/sa_bench.py --chunk 1 --repeats "${REPEATS:-1}" "$@" \
    ${sets[@]+"${sets[@]}"} --out "$out/$file"
}
field() {  # field SUMMARY_JSON KEY: a top-level number of summary.json (written with indent=2)
  sed -n "s/^  \"$2\": \([^,]*\),\{0,1\}$/\1/p" "$1"
}
seconds() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }

case $mode in
  bench)
    t=${STEP_TIMEOUT:-300}
    batch=${BATCH:-1024 8192 32768}
    # shellcheck disable=SC2086  # BATCH and C_BATCH are lists of numbers
    cli bench --batch $batch --closed-loop $batch --steps 200 --repeats 2 --c-batch ${C_BATCH:-1024 4096} \
      ${sets[@]+"${sets[@]}"} --append "$out/bench_gpu.md"
    peak bench_gpu.md
    ;;

  sa|scale)
    t=${STEP_TIMEOUT:-400}
    if [ "$mode" = sa ]; then pops=${POPS:-4096 1024}; file=sa_gpu.md; else pops=${POPS:-256 16384 32768}; file=sa_scale.md; fi
    # shellcheck disable=SC2086
    sa "$file" --population $pops
    peak "$file"
    ;;

  solver)
    t=${STEP_TIMEOUT:-120}
    variant() {  # variant LABEL XLA_FLAGS [--set ...]
      local label=$1 flags=$2; shift 2
      echo "### $label (XLA_FLAGS=$flags)" >> "$out/sa_solver.md"
      XLA_FLAGS=$flags sa sa_solver.md --population 4096 "$@" | tail -1
    }
    # The default first: it is the figure that matters if the call is cut short.
    variant "default (Newton 4 / line search 4)" "${XLA_FLAGS:-}"
    variant "line search 8" "${XLA_FLAGS:-}" --set sim.ls_iterations=8
    variant "line search 2" "${XLA_FLAGS:-}" --set sim.ls_iterations=2
    variant "Triton GEMMs" "${XLA_FLAGS:+$XLA_FLAGS }--xla_gpu_triton_gemm_any=true"
    peak sa_solver.md
    ;;

  startup)
    t=${STEP_TIMEOUT:-200}
    rm -rf "$work/paper-cache"
    [ -f "$out/startup.md" ] || printf '%s\n' "| start | whole command s | iterations | develop loop s |" "|---|---:|---:|---:|" \
      | tee "$out/startup.md"
    for start in cold warm; do
      dir=$work/paper-$start
      rm -rf "$dir"
      t0=$(date +%s.%N)
      cli develop configs/paper.yaml --run-dir "$dir" --max-iterations 10 --set run.compile_cache="$work/paper-cache" \
        ${sets[@]+"${sets[@]}"} 2>&1 | tr '\r' '\n' | tail -3
      t1=$(date +%s.%N)
      if [ -f "$dir/summary.json" ]; then
        s=$dir/summary.json
        echo "| $start | $(seconds "$t0" "$t1") | $(field "$s" iterations_done) | $(seconds 0 "$(field "$s" wall_seconds)") |" \
          | tee -a "$out/startup.md"
      else
        echo "| $start | did not finish in $t s | | |" | tee -a "$out/startup.md"
      fi
    done
    peak startup.md
    ;;

  paper)
    seg=${SEGMENT_S:-450}
    dir=$work/paper-run
    rm -rf "$dir"
    t0=$(date +%s)
    timeout -s TERM -k 120 "$seg" python3 -m mjx_infant.cli develop configs/paper.yaml --run-dir "$dir" \
      ${sets[@]+"${sets[@]}"} 2>&1 | tr '\r' '\n' | grep -v '^[[:space:]]*$' > "$out/paper_log.txt"
    rc=${PIPESTATUS[0]}
    t1=$(date +%s)
    card=$(nvidia-smi --query-gpu=name --format=csv,noheader | head -1)
    if [ -f "$dir/summary.json" ]; then
      s=$dir/summary.json
      echo "$card: whole command $((t1 - t0)) s (exit $rc); $(field "$s" iterations_done) of $(field "$s" iterations_total)" \
        "iterations; develop loop $(seconds 0 "$(field "$s" wall_seconds)") s; best U $(field "$s" best_U)" | tee -a "$out/paper.md"
      cp "$s" "$out/paper_summary.json"
    else
      echo "$card: whole command $((t1 - t0)) s (exit $rc); no summary.json" | tee -a "$out/paper.md"
    fi
    peak paper.md
    tail -n 3 "$out/paper_log.txt"
    ;;

  resume)
    t=${STEP_TIMEOUT:-120}
    pop=${DET_POP:-256}
    for v in ${RESUME_VARIANTS:-default deterministic}; do
      case $v in
        default) flags=${XLA_FLAGS:-} ;;
        deterministic) flags="${XLA_FLAGS:+$XLA_FLAGS }--xla_gpu_deterministic_ops=true" ;;
        *) echo "gpu.sh resume: unknown variant $v (default, deterministic)" >&2; exit 2 ;;
      esac
      q=(configs/quick.yaml --set anneal.population="$pop" --set run.compile_cache="$work/quick-cache-$v" ${sets[@]+"${sets[@]}"})
      a=$work/resume-$v-a b=$work/resume-$v-b c=$work/resume-$v-c
      rm -rf "$a" "$b" "$c"
      run() { XLA_FLAGS=$flags cli "$@" > /dev/null 2>&1; }
      echo "### configs/quick.yaml, $pop chains, $v (XLA_FLAGS=$flags)" | tee -a "$out/resume_gpu.md"
      if run develop "${q[@]}" --run-dir "$a" && run develop "${q[@]}" --run-dir "$b" --max-iterations 10 && run resume "$b"; then
        python3 benchmarks/compare_runs.py "$a" "$b" --label "uninterrupted vs stopped at 10 and resumed" | tee -a "$out/resume_gpu.md"
      else
        echo "resume check did not finish (each step had $t s)" | tee -a "$out/resume_gpu.md"
      fi
      if [ "${REPEAT:-0}" = 1 ] && run develop "${q[@]}" --run-dir "$c"; then
        python3 benchmarks/compare_runs.py "$a" "$c" --label "uninterrupted vs uninterrupted again" | tee -a "$out/resume_gpu.md"
      fi
    done
    peak resume_gpu.md
    ;;

  warp)
    t=${STEP_TIMEOUT:-300}
    for b in ${BACKENDS:-warp jax}; do
      echo "### sim.impl=$b" >> "$out/sa_backend.md"
      sa sa_backend.md --population 4096 --set sim.impl="$b" | tail -1
    done
    for b in ${BACKENDS:-warp jax}; do
      cli bench --batch 4096 --closed-loop 4096 --steps 200 --repeats 2 --c-threads 0 --set sim.impl="$b" \
        ${sets[@]+"${sets[@]}"} --append "$out/bench_backend.md" | tail -3
    done
    if [ "${BIG:-0}" = 1 ]; then
      echo "### sim.impl=warp" >> "$out/sa_backend.md"
      sa sa_backend.md --population 16384 --set sim.impl=warp | tail -1
    fi
    peak sa_backend.md
    ;;

  fidelity)
    t=${STEP_TIMEOUT:-540}
    init=()
    [ -n "${INITIAL:-}" ] && init=(--initial "$INITIAL" --spread "${SPREAD:-0.05}")
    timeout -k 10 "$t" python3 benchmarks/solver_fidelity.py --sets "${SETS:-48}" --only "${ONLY:-}" \
      ${init[@]+"${init[@]}"} ${sets[@]+"${sets[@]}"} --out "$out/fidelity.md"
    if [ "${C_STEPS:-1500}" -gt 0 ]; then
      timeout -k 10 "$t" python3 benchmarks/backend_vs_c.py --steps "${C_STEPS:-1500}" --out "$out/backend_vs_c.md"
    fi
    peak fidelity.md
    ;;

  multi)
    t=${STEP_TIMEOUT:-300}
    export NCCL_NVLS_ENABLE=0  # NVLink multicast stays off
    n=$(nvidia-smi -L | wc -l)
    per_gpu=${PER_GPU:-4096}
    total=${TOTAL:-16384}
    for g in 1 2 4 8; do
      [ "$g" -le "$n" ] || break
      devs=$(seq -s, 0 $((g - 1)))
      CUDA_VISIBLE_DEVICES=$devs REPEATS=${REPEATS:-2} sa weak.md --population $((per_gpu * g))
      CUDA_VISIBLE_DEVICES=$devs REPEATS=${REPEATS:-2} sa strong.md --population "$total"
    done
    all=$(seq -s, 0 $((n - 1)))
    one=$work/same-seed-1 many=$work/same-seed-$n
    rm -rf "$one" "$many"
    if CUDA_VISIBLE_DEVICES=0 cli develop configs/paper.yaml --run-dir "$one" --max-iterations 10 \
         --set anneal.population="$total" ${sets[@]+"${sets[@]}"} > /dev/null 2>&1 \
       && CUDA_VISIBLE_DEVICES=$all cli develop configs/paper.yaml --run-dir "$many" --max-iterations 10 \
         --set anneal.population="$total" ${sets[@]+"${sets[@]}"} > /dev/null 2>&1; then
      python3 benchmarks/compare_runs.py "$one" "$many" --label "the same seed, $total chains: 1 GPU vs $n GPUs" \
        | tee -a "$out/same_seed.md"
    else
      echo "same-seed check did not finish (each run had $t s)" | tee -a "$out/same_seed.md"
    fi
    peak weak.md
    ;;

esac

# configs/study/islands.yaml at a 0.5 s cycle (the paper's 0.25 s swing, duty 0.5), where the
# objective's optimum with gains re-tuned per pattern is clear (issue 41).
# Run:    mjx-infant sweep configs/study/islands_fast.yaml --sweep-dir runs/study-islands-fast
# Report: mjx-infant study runs/study-islands-fast --compare configs/params/diagonal.json --reference given --export results/islands_fast
base: islands.yaml
set: {cpg.period: 0.5}

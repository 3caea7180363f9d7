# configs/study/islands_merge.yaml at a 0.5 s cycle, as configs/study/islands_fast.yaml is
# configs/study/islands.yaml: the islands merged at the efficient stage's start.
# Run:    mjx-infant sweep configs/study/islands_fast_merge.yaml --sweep-dir runs/study-islands-fast-merge
# Report: mjx-infant study runs/study-islands-fast-merge --compare configs/params/diagonal.json --reference given --export results/islands_fast_merge
base: islands_merge.yaml
set: {cpg.period: 0.5}

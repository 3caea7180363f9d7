# configs/study/islands_refine.yaml at a 0.5 s cycle, as configs/study/islands_fast.yaml is
# configs/study/islands.yaml: the islands refined around the winner at the efficient stage's start.
# Run:    mjx-infant sweep configs/study/islands_fast_refine.yaml --sweep-dir runs/study-islands-fast-refine
# Report: mjx-infant study runs/study-islands-fast-refine --compare configs/params/diagonal.json --reference given --export results/islands_fast_refine
base: islands_refine.yaml
set: {cpg.period: 0.5}

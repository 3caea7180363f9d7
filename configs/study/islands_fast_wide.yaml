# configs/study/islands_wide.yaml at a 0.5 s cycle, as configs/study/islands_fast.yaml is
# configs/study/islands.yaml: the merged islands' budget on a population four times as wide.
# Measured (results/REPORT.md, "the same budget on a population four times as wide"): it does not
# help; the phases land on the landscape's pattern no more often at 0.5 s and less often at 1.0 s.
# Run:    mjx-infant sweep configs/study/islands_fast_wide.yaml --sweep-dir runs/study-islands-fast-wide
# Report: mjx-infant study runs/study-islands-fast-wide --compare configs/params/diagonal.json --reference given --export results/islands_fast_wide
base: islands_wide.yaml
set: {cpg.period: 0.5}

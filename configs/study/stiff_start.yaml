# The control of configs/study/entrained.yaml: the same stiff untrained start
# (configs/params/untrained_stiff.json) with the paper's hand reflex (`reflex.crossed` off), 8
# seeds, everything else configs/study/base.yaml's. The two differ in the reflex alone, so
# together they say what the crossed reflex adds and what the start does (results/REPORT.md).
# Run:    mjx-infant sweep configs/study/stiff_start.yaml --sweep-dir runs/study-stiff
# Report: mjx-infant study runs/study-stiff --reference stiff-start --compare configs/params/diagonal.json --export results/stiff_start
base: base.yaml
set: {anneal.initial: configs/params/untrained_stiff.json}
axes:
  anneal.seed: [0, 1, 2, 3, 4, 5, 6, 7]
  arm:
    stiff-start: {}

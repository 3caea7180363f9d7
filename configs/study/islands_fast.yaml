# configs/study/islands.yaml at a 0.5 s cycle (the paper's 0.25 s swing, duty 0.5), where the
# objective's optimum with gains re-tuned per pattern is clear (issue 41): only cpg.period differs.
# Run:    mjx-infant sweep configs/study/islands_fast.yaml --sweep-dir runs/study-islands-fast
# Report: mjx-infant study runs/study-islands-fast --compare configs/params/diagonal.json --reference given --export results/islands_fast
base: base.yaml
set: {anneal.islands: [start, trot, ls_walk, ds_walk], cpg.period: 0.5}
axes:
  anneal.seed: [0, 1, 2, 3, 4, 5, 6, 7]
  arm:
    given: {}
    random: {anneal.untrained: random}

# A follow-up of the stage-order study (results/REPORT.md): the paper's order alone, 8 seeds, with
# the default optimiser, population annealing (`anneal.mode: walkers`, its default step-size rate
# 0.3), in place of the study's independent chains; everything else as configs/study/base.yaml,
# the same untrained start, budget and scales. It asks whether the walkers' faster descent on the
# test functions (docs/benchmarks.md) grows a better crawl from the untrained body.
# Run:    mjx-infant sweep configs/study/walkers.yaml --sweep-dir runs/study-walkers
# Report: mjx-infant study runs/study-walkers --compare configs/params/diagonal.json --export results/walkers
base: base.yaml
set: {anneal.mode: walkers, anneal.adapt_rate: 0.3}
axes:
  anneal.seed: [0, 1, 2, 3, 4, 5, 6, 7]
  arm:
    paper: {}

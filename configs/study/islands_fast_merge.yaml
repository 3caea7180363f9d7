# configs/study/islands_fast.yaml with the islands merged at the efficient stage's start: every
# island takes the states of the one holding the lowest standing cost under that stage's weights
# (the landscape's), so that all 8 walkers tune the winning pattern's gains through the last 40
# iterations instead of 2 (schedule.stages.*.merge, optim/anneal.py). Only that key differs.
# Run:    mjx-infant sweep configs/study/islands_fast_merge.yaml --sweep-dir runs/study-islands-fast-merge
# Report: mjx-infant study runs/study-islands-fast-merge --compare configs/params/diagonal.json --reference given --export results/islands_fast_merge
base: base.yaml
set: {anneal.islands: [start, trot, ls_walk, ds_walk], cpg.period: 0.5, schedule.stages.efficient.merge: true}
axes:
  anneal.seed: [0, 1, 2, 3, 4, 5, 6, 7]
  arm:
    given: {}
    random: {anneal.untrained: random}

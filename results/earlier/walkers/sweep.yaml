base: /work/main/configs/study/base.yaml
set:
  anneal.mode: walkers
  anneal.adapt_rate: 0.3
axes:
  anneal.seed:
  - 0
  - 1
  - 2
  - 3
  - 4
  - 5
  - 6
  - 7
  arm:
    paper: {}

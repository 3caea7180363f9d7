base: /work/main/configs/study/base.yaml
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

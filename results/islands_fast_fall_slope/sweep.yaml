base: /work/main/configs/study/base.yaml
set:
  anneal.islands:
  - start
  - trot
  - ls_walk
  - ds_walk
  schedule.stages.efficient.merge: true
  cpg.period: 0.5
  objective.fall_slope: 1.0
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
    given: {}
    random:
      anneal.untrained: random

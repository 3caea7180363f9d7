base: /work/main/configs/study/base.yaml
set:
  anneal.islands:
  - start
  - trot
  - ls_walk
  - ds_walk
  cpg.period: 0.5
  schedule.stages.efficient.merge: true
  schedule.stages.tones.iterations: 15
  schedule.stages.primitive.iterations: 15
  schedule.stages.efficient.iterations: 60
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

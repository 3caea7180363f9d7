base: /work/main/configs/study/base.yaml
set:
  anneal.islands:
  - start
  - trot
  - ls_walk
  - ds_walk
  cpg.period: 0.5
  schedule.stages.efficient.merge: true
  anneal.population: 32
  schedule.ramp: 2
  schedule.stages.tones.iterations: 9
  schedule.stages.primitive.iterations: 9
  schedule.stages.efficient.iterations: 9
  schedule.stages.bipedal.iterations: 3
  run.checkpoint_every: 10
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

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
    alpha-reversed:
      schedule.stages.tones.alpha: 0.1
      schedule.stages.efficient.alpha: 0.9
    final-only:
      schedule.order:
      - bipedal
      schedule.stages.bipedal.iterations: 100
    middle-first:
      schedule.stages.tones.alpha: 0.5
      schedule.stages.primitive.alpha: 0.9

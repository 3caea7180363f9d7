base: /work/main/configs/study/base.yaml
set:
  anneal.initial: configs/params/untrained_stiff.json
  reflex.crossed: true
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
    entrained: {}

base: /work/main/configs/study/base.yaml
set:
  schedule.order:
  - efficient
  schedule.ramp: 0
  anneal.jump: 0.0
  anneal.random_start: []
  schedule.stages.efficient.iterations: 10
  schedule.stages.efficient.groups:
  - gains:neck
  - gains:trunk
  - gains:hips
  - gains:arms
  - gains:legs
  schedule.stages.efficient.eye: 0.0
  run.chunk: 5
  run.checkpoint_every: 25
  anneal.population: 4
axes:
  cell:
    ra0-rl0:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra0-rl0.json
    ra0-rl1:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra0-rl1.json
    ra0-rl2:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra0-rl2.json
    ra0-rl3:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra0-rl3.json
    ra0-rl4:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra0-rl4.json
    ra0-rl5:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra0-rl5.json
    ra0-rl6:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra0-rl6.json
    ra0-rl7:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra0-rl7.json
    ra1-rl0:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra1-rl0.json
    ra1-rl1:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra1-rl1.json
    ra1-rl2:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra1-rl2.json
    ra1-rl3:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra1-rl3.json
    ra1-rl4:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra1-rl4.json
    ra1-rl5:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra1-rl5.json
    ra1-rl6:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra1-rl6.json
    ra1-rl7:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra1-rl7.json
    ra2-rl0:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra2-rl0.json
    ra2-rl1:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra2-rl1.json
    ra2-rl2:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra2-rl2.json
    ra2-rl3:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra2-rl3.json
    ra2-rl4:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra2-rl4.json
    ra2-rl5:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra2-rl5.json
    ra2-rl6:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra2-rl6.json
    ra2-rl7:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra2-rl7.json
    ra3-rl0:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra3-rl0.json
    ra3-rl1:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra3-rl1.json
    ra3-rl2:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra3-rl2.json
    ra3-rl3:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra3-rl3.json
    ra3-rl4:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra3-rl4.json
    ra3-rl5:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra3-rl5.json
    ra3-rl6:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra3-rl6.json
    ra3-rl7:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra3-rl7.json
    ra4-rl0:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra4-rl0.json
    ra4-rl1:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra4-rl1.json
    ra4-rl2:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra4-rl2.json
    ra4-rl3:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra4-rl3.json
    ra4-rl4:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra4-rl4.json
    ra4-rl5:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra4-rl5.json
    ra4-rl6:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra4-rl6.json
    ra4-rl7:
      anneal.initial: /work/main/runs/landscape-handset/starts/ra4-rl7.json
  ratio:
    r0.5:
      objective.progress_ref: 0.4744
    r1:
      objective.progress_ref: 0.2372
    r2:
      objective.progress_ref: 0.1186

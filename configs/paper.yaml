# The paper's setting (section 4.1, 5): the four developmental stages in order, alpha >> beta, then
# alpha ~ beta, then alpha << beta, then the bipedal stage that raises the eyes; nominal swing
# 0.25 s; SA over gains, phase offsets and the torso twist from an untrained start (the middle of
# the bounds: all limbs in phase at pi, moderate gains). Sized for one GPU: 4096 walkers x 3 s.
# The walkers are population annealing, SA's population form (docs/annealing.md); `mode: chains`
# runs 4096 independent SA chains instead.
episode:
  seconds: 3.0
cpg:
  swing_duration: 0.25
anneal:
  population: 4096
  mode: walkers
  islands: [start, trot, ls_walk, ds_walk]  # 1024 walkers on each pattern (optim/islands.py)
  t0: 1.0
  sigma0: 0.08
schedule:
  order: [tones, primitive, efficient, bipedal]
  ramp: 20
  stages:
    tones: {iterations: 200, alpha: 0.9}
    primitive: {iterations: 200, alpha: 0.5}
    efficient: {iterations: 200, alpha: 0.1}
    bipedal: {iterations: 100, alpha: 0.1, eye: 1.0}
run:
  chunk: 10
  checkpoint_every: 50

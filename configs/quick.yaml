# The README's main job: a crawl grown from the untrained body in about 3 minutes on 2 CPU cores,
# compile included. The untrained robot (the middle of every bound: all limbs in phase, soft
# gains) falls within 1.5 s; `mjx-infant analyze` on the run folder shows the trained one against
# it. 8 annealing walkers, 5 s episodes, the paper's four stages; the objective's scales are the
# study's (configs/study/base.yaml, measured on 5 s episodes of the untrained body).
episode:
  seconds: 5.0
anneal:
  population: 8
  best_evals: 2
schedule:
  ramp: 3
  stages:
    tones: {iterations: 20}
    primitive: {iterations: 20}
    efficient: {iterations: 20}
    bipedal: {iterations: 10}
objective:
  tracking_ref: 1.885
  progress_ref: 0.2372
  power_ref: 109.1
  eye_ref: 0.142
run:
  chunk: 5
  checkpoint_every: 10

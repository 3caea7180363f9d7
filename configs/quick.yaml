# A small developmental run that finishes on 2 CPU cores in under 3 minutes, compile included:
# the README's main job. 8 annealing walkers, 1 s episodes, the paper's four stages of 5 iterations each.
episode:
  seconds: 1.0
anneal:
  population: 8
  initial: configs/params/diagonal.json
  init_spread: 0.05
  sigma0: 0.05
  t0: 0.05
  reheat: 1.5
schedule:
  ramp: 2
  stages:
    tones: {iterations: 5}
    primitive: {iterations: 5}
    efficient: {iterations: 5}
    bipedal: {iterations: 5}
run:
  chunk: 5
  checkpoint_every: 10

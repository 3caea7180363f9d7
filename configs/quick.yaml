# The README's main job: a crawl grown from the untrained body in a few minutes on 2 CPU cores,
# compile included. The untrained robot (the middle of every bound: all limbs in phase, soft
# gains) falls within 1.5 s; `mjx-infant analyze` on the run folder shows the trained one against
# it, re-simulated for 12 s. 8 annealing walkers, 8 s episodes (a crawl selected on 5 s ones often
# falls soon after 5 s), the paper's four stages. The objective's scales are the study's
# (configs/study/base.yaml, measured on 5 s episodes of the untrained body): tracking, progress
# and power all grow with the episode, so their ratios, and the stages' alpha:beta, hold.
episode:
  seconds: 8.0
anneal:
  population: 8
  best_evals: 2
  # two walkers on each of four phase patterns, each island tuning its own gains (optim/islands.py):
  # the start's own (all in phase), the trot and the two singlefoot walks
  islands: [start, trot, ls_walk, ds_walk]
schedule:
  ramp: 3
  stages:
    tones: {iterations: 15}
    primitive: {iterations: 15}
    efficient: {iterations: 15}
    bipedal: {iterations: 5}
objective:
  tracking_ref: 1.885
  progress_ref: 0.2372
  power_ref: 109.1
  eye_ref: 0.142
run:
  chunk: 5
  checkpoint_every: 10

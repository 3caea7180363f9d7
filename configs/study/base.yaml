# The stage-order study's common settings, sized for a 2-core CPU with the MuJoCo C engine (see
# results/REPORT.md for the size and why): 8 chains x 5 s episodes, 100 iterations through the four
# stages, from the untrained start (the middle of every bound: one defined untrained robot for every
# arm and seed, so that arms differ only in their schedule and seeds only in the search's random
# numbers and the rollouts' initial-state noise). The objective's reference scales are the
# untrained population's median term magnitudes on these 5 s episodes, measured with
#   python benchmarks/calibrate_scales.py configs/study/base.yaml --samples 64
# so that each term enters U at about 1 at the start and alpha / w is the tracking-progress balance
# in effect. Episodes are 5 s because a crawl that lasts cannot be selected from 2 s ones: trained
# on 2 s (`--set episode.seconds=2.0` with that length's scales, results/REPORT.md), most final
# bests fall soon after.
episode:
  seconds: 5.0
anneal:
  population: 8
  mode: walkers

  best_evals: 2         # the race: 2 x 2 fresh rollouts per iteration, so 2P + 4 = 20 in all, as before
  sigma0: 0.08
  initial: ""
  init_spread: 0.0
schedule:
  order: [tones, primitive, efficient, bipedal]
  ramp: 5
  stages:
    tones: {iterations: 30, alpha: 0.9}
    primitive: {iterations: 30, alpha: 0.5}
    efficient: {iterations: 30, alpha: 0.1}
    bipedal: {iterations: 10, alpha: 0.1, eye: 1.0}
objective:
  tracking_ref: 1.885
  progress_ref: 0.2372
  power_ref: 109.1
  eye_ref: 0.142
run:
  chunk: 5
  checkpoint_every: 25

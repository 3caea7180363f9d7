# The paper arm with the search that crosses phase basins (issue 41): configs/study/base.yaml's
# settings and budget (8 walkers x 5 s episodes, 100 iterations through the four stages, 2P + 4
# rollouts an iteration), its walkers split over four islands seeded on the start's phases, the
# trot and the two singlefoot walks (optim/islands.py), at the project's 1.0 s cycle. Two arms:
# the project's one untrained start (the middle of every bound), and each seed's own random
# untrained start (phases uniform, gains in the top half of their bounds, falling within 2 s).
# Run:    mjx-infant sweep configs/study/islands.yaml --sweep-dir runs/study-islands
# Report: mjx-infant study runs/study-islands --compare configs/params/diagonal.json --reference given --export results/islands
base: base.yaml
set: {anneal.islands: [start, trot, ls_walk, ds_walk]}
axes:
  anneal.seed: [0, 1, 2, 3, 4, 5, 6, 7]
  arm:
    given: {}
    random: {anneal.untrained: random}

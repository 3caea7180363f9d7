# The paper's order alone, 8 seeds, with the search of configs/study/base.yaml (stage temperatures
# set by each stage's uphill moves, phases on the circle with gait-transition moves, the best chosen
# by a race on fresh rollouts): the first test of whether the stages develop, before the four-arm
# study (stage_order.yaml). The same budget per iteration as the earlier study (2P + 4 = 20 rollouts).
# Run:    mjx-infant sweep configs/study/paper.yaml --sweep-dir runs/study-paper
# Report: mjx-infant study runs/study-paper --compare configs/params/diagonal.json --export results/paper_arm
base: base.yaml
axes:
  anneal.seed: [0, 1, 2, 3, 4, 5, 6, 7]
  arm:
    paper: {}

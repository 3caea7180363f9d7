# A shape axis: the population size changes array shapes, so each value is its own group (its own
# compile), run one after another; the seeds inside a group still share one program.
# `mjx-infant sweep configs/sweeps/population.yaml --plan` shows the two groups.
base: ../quick.yaml
axes:
  anneal.population: [8, 16]
  anneal.seed: [0, 1]

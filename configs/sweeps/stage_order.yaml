# The paper's claim that the order of the developmental stages matters (section 6): three seeds x
# {the paper's order, the reversed order, no schedule (the efficient-crawl objective with every
# parameter tuning from the start, for the same number of iterations)}. All nine points differ only
# in numbers (the schedule is a per-iteration table of equal length), so they run as one program:
# 9 points x 8 chains on quick.yaml's budget (CPU: a few minutes). For the paper's scale use
# `--set` or a base of ../paper.yaml with schedule.stages.efficient.iterations matching its total.
base: ../quick.yaml
axes:
  anneal.seed: [0, 1, 2]
  order:
    paper: {}
    reversed: {schedule.order: [bipedal, efficient, primitive, tones]}
    none: {schedule.order: [efficient], schedule.stages.efficient.iterations: 20}

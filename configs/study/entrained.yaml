# The paper's order, 8 seeds, with the two changes the phase landscape and the entrainment runs
# point to (results/REPORT.md): the stiff untrained start that falls like the paper's
# (configs/params/untrained_stiff.json: K_P 40, K_PB 60, the sides in anti-phase) and the crossed
# hand reflex (`reflex.crossed`: crossed inhibition and a crossed phase reset, the one network
# that pulled the hands toward anti-phase at fixed gains). Local load feedback stays off: at the
# hand-set gains it made 8 of 8 rollouts fall (results/entrainment). Everything else, the search
# and its budget included, is configs/study/base.yaml's, so the result sits beside the paper arm
# of results/stage_order.
# Run:    mjx-infant sweep configs/study/entrained.yaml --sweep-dir runs/study-entrained
# Report: mjx-infant study runs/study-entrained --reference entrained --compare configs/params/diagonal.json --export results/entrained
base: base.yaml
set: {anneal.initial: configs/params/untrained_stiff.json, reflex.crossed: true}
axes:
  anneal.seed: [0, 1, 2, 3, 4, 5, 6, 7]
  arm:
    entrained: {}

# configs/study/islands_fast_merge.yaml (the 0.5 s merged islands) with the search led toward
# standing longer: a fallen rollout's penalty grows with the share of the episode spent fallen
# (objective.fall_slope, docs/annealing.md); every reported score is U.
# Run:    mjx-infant sweep configs/study/islands_fast_fall_slope.yaml --sweep-dir runs/study-islands-fast-fall-slope
# Report: mjx-infant study runs/study-islands-fast-fall-slope --compare configs/params/diagonal.json --reference given --export results/islands_fast_fall_slope
base: islands_fast_merge.yaml
set: {objective.fall_slope: 1.0}

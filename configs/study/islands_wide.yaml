# configs/study/islands_merge.yaml (the project's 1.0 s cycle) with the same rollout budget spent
# on a population four times as wide: 32 members (4 islands of 8) for 30 iterations, stages 9, 9,
# 9, 3 in place of 30, 30, 30, 10 (the same proportions; the ramp 2 for 5). Each iteration costs
# 2P + 2 best_evals = 68 rollouts, so a seed's search spends 2,040 against 2,000. From one
# untrained start the searches of a fixed pattern's gains settle in basins that the first
# iterations' luck picks (results/REPORT.md); a wider population might sample more of them at
# once. Measured (results/REPORT.md, "the same budget on a population four times as wide"): it
# does not help; the phases land on the landscape's pattern no more often at 0.5 s and less
# often at 1.0 s.
# Run:    mjx-infant sweep configs/study/islands_wide.yaml --sweep-dir runs/study-islands-wide
# Report: mjx-infant study runs/study-islands-wide --compare configs/params/diagonal.json --reference given --export results/islands_wide
base: islands_merge.yaml
set: {anneal.population: 32, schedule.ramp: 2, schedule.stages.tones.iterations: 9,
      schedule.stages.primitive.iterations: 9, schedule.stages.efficient.iterations: 9,
      schedule.stages.bipedal.iterations: 3, run.checkpoint_every: 10}

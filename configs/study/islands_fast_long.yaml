# configs/study/islands_fast_merge.yaml at twice the budget: stages 60, 60, 60, 20 (4,000 rollouts
# a seed against 2,000), the same proportions. Not an issue-41 arm (those are at the stage-order
# study's budget): it asks whether the 0.5 s study's gap to the landscape's reference closes with
# budget, as a fixed-pattern search of the peak's gains gains about 1 U between 720 and 2,000
# rollouts (results/REPORT.md, "How much of the 0.5 s peak's score").
# Run:    mjx-infant sweep configs/study/islands_fast_long.yaml --sweep-dir runs/study-islands-fast-long
# Report: mjx-infant study runs/study-islands-fast-long --compare configs/params/diagonal.json --reference given --export results/islands_fast_long
base: islands_fast_merge.yaml
set: {schedule.stages.tones.iterations: 60, schedule.stages.primitive.iterations: 60,
      schedule.stages.efficient.iterations: 60, schedule.stages.bipedal.iterations: 20}

# configs/study/islands_fast_merge.yaml with the same 100 iterations spent mostly under the
# efficient stage's weights (the landscape's): tones 15, primitive 15, efficient 60, bipedal 10,
# in place of 30, 30, 30, 10. A fixed-pattern search of the 0.5 s peak's gains from the untrained
# start gains about 1 U between 720 and 2,000 rollouts (results/REPORT.md), so this asks whether the
# budget under the final weights is what holds the islands short of the peak.
# Run:    mjx-infant sweep configs/study/islands_fast_efficient.yaml --sweep-dir runs/study-islands-fast-efficient
# Report: mjx-infant study runs/study-islands-fast-efficient --compare configs/params/diagonal.json --reference given --export results/islands_fast_efficient
base: islands_fast_merge.yaml
set: {schedule.stages.tones.iterations: 15, schedule.stages.primitive.iterations: 15,
      schedule.stages.efficient.iterations: 60}

# configs/study/islands.yaml (the project's 1.0 s cycle) with the islands merged at the efficient
# stage's start: every island takes the states of the one holding the lowest standing cost under
# that stage's weights (the landscape's), so that all 8 walkers tune the winning pattern's gains
# through the last 40 iterations instead of 2 (schedule.stages.*.merge, optim/anneal.py).
# Run:    mjx-infant sweep configs/study/islands_merge.yaml --sweep-dir runs/study-islands-merge
# Report: mjx-infant study runs/study-islands-merge --compare configs/params/diagonal.json --reference given --export results/islands_merge
base: islands.yaml
set: {schedule.stages.efficient.merge: true}

# configs/study/islands.yaml (the project's 1.0 s cycle) with the islands refined at the efficient
# stage's start: every island takes the states of the one holding the lowest standing cost under
# that stage's weights (the landscape's), and island k's legs then land c_k / 8 cycle later,
# c = 0, 1, -1, 2: the winning pattern and its neighbours 1/8 and 1/4 cycle along its line (on the
# symmetrical line, D, D - 12.5, D + 12.5, D - 25), each tuning the winner's gains on its own pattern
# through the last 40 iterations (schedule.stages.*.refine, optim/anneal.py).
# Run:    mjx-infant sweep configs/study/islands_refine.yaml --sweep-dir runs/study-islands-refine
# Report: mjx-infant study runs/study-islands-refine --compare configs/params/diagonal.json --reference given --export results/islands_refine
base: islands.yaml
set: {schedule.stages.efficient.refine: 0.125}

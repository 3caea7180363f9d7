# Issue 42's moonshot: the paper arm grown with the islands search (configs/study/islands.yaml)
# under the one ingredient whose landscape peaks at the trot, the torque-squared effort
# (results/ingredients/torque2: D 50 first, U -1.68 +- 0.01 against D 37.5's -1.60 +- 0.08), at the
# project's 1.0 s cycle, from the project's untrained start and from each seed's own random one. power_ref is the untrained population's
# median squared-torque integral on 5 s (python benchmarks/calibrate_scales.py configs/study/base.yaml
# --samples 64 --set episode.effort=torque_squared).
# Run:    mjx-infant sweep configs/study/islands_torque.yaml --sweep-dir runs/study-islands-torque
# Report: mjx-infant study runs/study-islands-torque --compare configs/params/diagonal.json --reference given --export results/islands_torque
base: islands.yaml
set: {episode.effort: torque_squared, objective.power_ref: 71.12}

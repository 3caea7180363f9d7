# A follow-up of the stage-order study (results/REPORT.md): the paper's order alone, 8 seeds, with
# each chain's limb and torso phase offsets drawn uniformly at random (`anneal.random_start`);
# everything else, the gains and twist at the middle of their bounds included, as
# configs/study/base.yaml. It tests why the phases stayed at the all-in-phase start there: the
# tones stage tunes the gains for the start's phase pattern, and each pattern with its gains is
# then a basin of its own (benchmarks/phase_shifts.py), so eight chains from one start explore one
# gait. It ran before the base config's scales were measured on 5 s episodes and keeps the
# earlier ones (measured on 2 s), as committed in results/earlier/random_phases (commit 078a8b4, before
# the search of issue 28: its results came from the reheated chains).
# Run:    mjx-infant sweep configs/study/random_phases.yaml --sweep-dir runs/study-phases
# Report: mjx-infant study runs/study-phases --compare configs/params/diagonal.json --export results/random_phases
base: base.yaml
set: {anneal.random_start: [gamma], objective.tracking_ref: 1.02, objective.progress_ref: 0.235,
      objective.power_ref: 58.4, objective.eye_ref: 0.204}
axes:
  anneal.seed: [0, 1, 2, 3, 4, 5, 6, 7]
  arm:
    paper: {}

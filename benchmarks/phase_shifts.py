"""Are a study's grown gaits local optima of the limb phases? Each seed's final best of one arm is
scored as grown and with the phase offsets of a pair of limbs shifted by half a cycle: the arms
(in phase <-> bound), the left limbs (<-> pace) and the left arm with the right leg (<-> trot).
These are the moves between the primary quadruped gaits. Scores are `mjx-infant study`'s common
score (U under the reference arm's final weights, the mean over 8 fresh rollouts of the training
length; lower is better), with the fraction of those rollouts that fell.

    python benchmarks/phase_shifts.py SWEEP_DIR [--arm paper] [--compare PARAMS_JSON ...] [--out FILE]

`--compare` scores a given parameter set the same way, e.g. configs/params/diagonal.json (the
hand-set trot), under the arm's config.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import jax.numpy as jnp

from mjx_infant.analysis import evaluation
from mjx_infant.jobs.runfolder import RunFolder, SweepFolder
from mjx_infant.model.body import LIMBS
from mjx_infant.optim import objective
from mjx_infant import experiment

from _table import Table, machine_line

SHIFTS = {"as grown": (), "arms + pi": ("left_arm", "right_arm"), "left + pi": ("left_arm", "left_leg"),
          "LA, RL + pi": ("left_arm", "right_leg")}


def shifted(params, limbs):
    d = jnp.asarray([math.pi if name in limbs else 0.0 for name in LIMBS], params.gamma.dtype)
    return params._replace(gamma=jnp.mod(params.gamma + d, 2 * math.pi))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweep_dir")
    ap.add_argument("--arm", default="paper")
    ap.add_argument("--compare", action="append", default=[], metavar="PARAMS_JSON")
    ap.add_argument("--out", default=None, help="append the markdown table to this file")
    args = ap.parse_args()
    pts = [p for p in evaluation.points(SweepFolder(args.sweep_dir)) if p.arm == args.arm]
    if not pts:
        raise SystemExit(f"{args.sweep_dir} has no points of the arm {args.arm!r}")
    cfg = RunFolder(pts[0].run_dir).load_config()
    final, scales = evaluation.final_weights(cfg), objective.scales(cfg.objective, cfg.episode.seconds)
    space, cache = experiment.space(cfg), {}
    table = Table(machine_line(args.sweep_dir, [f"arm={args.arm}"]), "",
                  "common score (fell fraction) of each final best, as grown and with a limb pair's phases "
                  "shifted by half a cycle", "",
                  "| seed | " + " | ".join(SHIFTS) + " |", "|---|" + "---:|" * len(SHIFTS))
    sets = [(f"seed {p.seed}", space.load(RunFolder(p.run_dir).best_params_file)) for p in pts]
    sets += [(Path(c).name, space.load(c)) for c in args.compare]
    for name, params in sets:
        cells = []
        for limbs in SHIFTS.values():
            s = evaluation.score(cfg, shifted(params, limbs), final, scales, cache=cache)
            cells.append(f"{s['score']:.2f} ({s['fell_rate']:.2f})")
        table.row(f"| {name} | " + " | ".join(cells) + " |")
    table.append_to(args.out)


if __name__ == "__main__":
    main()

"""Which gain groups make a body stand at one phase pattern: the landscape's score of a parameter
set with each developmental group's gains (K_P and K_D; the trunk's K_PB, K_DB) swapped between
two sets, and of every gain set to one share of its log-span.

    python benchmarks/gain_groups.py [--config configs/study/base.yaml] [--set cpg.period=0.5]
        [--good configs/params/diagonal.json] [--bad ''] [--cell 0.5 0.25] [--keys 16]
        [--levels 0.6 0.7 0.8] [--out FILE]

`--good` and `--bad` are parameter files ('' is the untrained start, the middle of every bound).
Every row takes the good set's twist and torso phase and the cell's limb phases (footfalls x, y
after the left arm, as `mjx-infant landscape` sets a cell), so that only gains differ. Score: U
under the efficient stage's weights without the eye term (the landscape's footing), mean and SD
over `--keys` rollouts of the training length, and the share of them that fell.
"""
from __future__ import annotations

import argparse

import jax.numpy as jnp
import numpy as np

from mjx_infant import experiment
from mjx_infant.analysis import evaluation
from mjx_infant.control.params import DEV_GROUPS
from mjx_infant.jobs import landscape
from mjx_infant.optim import objective

from _table import Table, machine_line


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/study/base.yaml")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--good", default="configs/params/diagonal.json")
    ap.add_argument("--bad", default="")
    ap.add_argument("--cell", nargs=2, type=float, default=(0.5, 0.25), metavar=("X", "Y"))
    ap.add_argument("--keys", type=int, default=16)
    ap.add_argument("--levels", nargs="*", type=float, default=(0.6, 0.7, 0.8))
    ap.add_argument("--out", help="append the table to this markdown file")
    args = ap.parse_args()

    cfg = experiment.load(args.config, args.set)
    space = experiment.space(cfg)
    weights = landscape.footing(cfg)
    scales = objective.scales(cfg.objective, cfg.episode.seconds)
    good, bad = (np.asarray(space.to_unit(space.initial(p))) for p in (args.good, args.bad))
    g = len(space.groups)
    gains = np.zeros(space.size, bool)
    gains[:2 * g + 2] = True  # K_P, K_D per group, then K_PB, K_DB
    cache: dict = {}
    table = Table(machine_line(args.config, args.set),
                  f"Cell x = {args.cell[0]:g}, y = {args.cell[1]:g}; good = {args.good or 'the untrained start'}, "
                  f"bad = {args.bad or 'the untrained start'}; {args.keys} rollouts a row.", "",
                  "| gains | U mean | U SD | fell |", "|---|---:|---:|---:|")

    def row(name: str, gains_from: np.ndarray) -> None:
        u = np.where(gains, gains_from, good)  # the good set's phases and twist
        p = landscape.at_cell(space.from_unit(jnp.asarray(u, jnp.float32)), *args.cell)
        s = evaluation.score(cfg, p, weights, scales, keys=args.keys, seed=1, cache=cache)
        table.row(f"| {name} | {s['score']:+.2f} | {s['score_sd']:.2f} | {s['fell_rate']:.2f} |")

    row("good", good)
    row("bad", bad)
    for group in DEV_GROUPS:
        m = space.group_mask((f"gains:{group}",)).astype(bool)
        row(f"good, {group} from bad", np.where(m, bad, good))
        row(f"bad, {group} from good", np.where(m, good, bad))
    both = space.group_mask(("gains:trunk", "gains:arms")).astype(bool)
    row("bad, trunk and arms from good", np.where(both, good, bad))
    for level in args.levels:
        row(f"every gain at {level:g} of its span", np.full(space.size, level))
    table.append_to(args.out)


if __name__ == "__main__":
    main()

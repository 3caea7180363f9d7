"""Vertical peak force per limb, in body weights, as Yozu et al. 2013 (Gait & Posture, pp. 293-295)
measured it in 8 infants crawling on hands and knees (forelimbs 0.631 +- 0.087, hindlimbs 0.638 +-
0.089 BW): for each support period after the transient, the peak of the limb's vertical reaction;
mean +- SD over the periods of the arms and of the legs.

    python benchmarks/peak_force.py PARAMS_OR_RUN_DIR ... [--config FILE] [--seconds 10] [--out FILE]

A run folder gives its best parameters under its own config; a params JSON runs under --config.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from mjx_infant import experiment
from mjx_infant.analysis import contacts
from mjx_infant.jobs import simulate
from mjx_infant.jobs.runfolder import RunFolder

from _table import Table, machine_line


def peaks(tr: dict, weight: float, a) -> tuple[list[float], list[float]]:
    """Per-support-period peak vertical force [BW] of the arms and of the legs."""
    t, c = contacts.clean_contact(tr["time"], tr["limb_contact"], a.min_stance, a.min_swing, a.transient)
    k0 = tr["time"].size - t.size
    force = tr["limb_force"][k0:] / weight
    out = ([], [])
    for limb in range(4):
        on = c[:, limb].astype(int)
        starts, ends = np.flatnonzero(np.diff(on) == 1) + 1, np.flatnonzero(np.diff(on) == -1) + 1
        for s in starts:
            e = ends[ends > s]
            if e.size:  # whole support periods only
                out[limb // 2].append(float(force[s:e[0], limb].max()))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sources", nargs="+")
    ap.add_argument("--config", default=None)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    table = Table(machine_line(args.config or "default", []), "",
                  f"vertical peak force per support period after the transient, {args.seconds:g} s rollout, in body "
                  "weights (infants: forelimbs 0.631 ± 0.087, hindlimbs 0.638 ± 0.089; Yozu et al. 2013)", "",
                  "| parameters | fell | arms, mean ± SD (n) | legs, mean ± SD (n) |", "|---|---:|---:|---:|")
    for src in args.sources:
        run = RunFolder(src) if Path(src).is_dir() else None
        cfg = run.load_config() if run else experiment.load(args.config)
        sim = simulate.simulator(cfg, args.seconds, traces=True)
        terms, tr = sim.one(sim.space.load(run.best_params_file if run else src))
        arms, legs = peaks(tr, sim.infant.weight, cfg.analysis)
        cell = lambda v: f"{np.mean(v):.3f} ± {np.std(v):.3f} ({len(v)})" if v else "–"  # noqa: E731
        table.row(f"| {src} | {'yes' if terms['fell'] else 'no'} | {cell(arms)} | {cell(legs)} |")
    table.append_to(args.out)


if __name__ == "__main__":
    main()

"""Does a parameter set crawl, and do its knees step? One closed-loop rollout, then its
`mjx_infant.analysis.gait.summarize`: the knee-step table (air time, clearance, landing ahead,
slip) and the gait (name, D, duty factors, stride period CV, limit cycle), both after the same
start transient.

    python benchmarks/crawl_check.py PARAMS.json SECONDS [--config CFG] [--set KEY=VALUE ...] [--skip 2]

PARAMS '' is the untrained start (the middle of every bound, as `mjx-infant simulate` without
--params).
"""
from __future__ import annotations

import argparse

import jax
import numpy as np

from mjx_infant import config, experiment
from mjx_infant.analysis import gait, steps
from mjx_infant.jobs import simulate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("params", help="parameter JSON ('' for the middle of every bound)")
    ap.add_argument("seconds", type=float)
    ap.add_argument("--config", default=None)
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--skip", type=float, default=2.0, help="start transient left out of the strides [s]")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    cfg = experiment.resolve(experiment.load(args.config, [*args.overrides, f"episode.seconds={args.seconds}"]))
    sim = simulate.simulator(cfg, traces=True)
    inf, space = sim.infant, sim.space
    p = space.load(args.params) if args.params else space.from_unit(jax.numpy.full(space.size, 0.5))
    terms, tr = sim.one(p, args.seed)
    s = gait.summarize(tr, config.replace(cfg.analysis, transient=args.skip), fell=bool(terms["fell"]),
                       knees=steps.Knees(inf.model, cfg.cpg.swing_duration, cfg.body.contact_radius))

    print(f"params {args.params or '(untrained: middle of the bounds)'}, {args.seconds:g} s on sim.impl="
          f"{cfg.sim.impl}, strides after {args.skip:g} s; nominal swing {cfg.cpg.swing_duration:g} s")
    print("| knee | strides | air / nominal swing (mean, min) | clearance mm (mean, min) "
          "| lands ahead mm (mean, min) | slip in support, % of stride (mean, max) | flights per cycle |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for knee in steps.KNEES:
        air, up, ahead, slip = (s[key][knee] for key in steps.KEYS)
        if not s["knee_strides"][knee]:
            print(f"| {knee} | 0 | - | - | - | - | - |")
            continue
        print(f"| {knee} | {s['knee_strides'][knee]} | {air['mean']:.2f}, {air['min']:.2f} "
              f"| {up['mean']:.1f}, {up['min']:.1f} | {ahead['mean']:.1f}, {ahead['min']:.1f} "
              f"| {slip['mean']:.0f}, {slip['max']:.0f} | {s['knee_flights_per_cycle'][knee]:.2f} |")
    k5 = min(int(np.searchsorted(tr["time"], 5.0 - 1e-9)), len(tr["time"]) - 1)
    fell = f"fell at {terms['fall_time']:.2f} s" if terms["fell"] else "did not fall"
    print(f"\nforward {tr['base'][k5, 0] - inf.qpos0[0]:.3f} m at {tr['time'][k5]:.2f} s, "
          f"{terms['forward']:.3f} m at {args.seconds:g} s; {fell}")
    print(f"gait {s['gait']}, D {s['diagonality_percent']:.1f} %, diagonal pairs in phase: "
          f"{s['diagonal_in_phase']}" + (f" ({s['reasons']['gait']})" if s["reasons"]["gait"] else ""))
    for key in ("duty_factor", "stride_period_s", "stride_period_cv"):
        print(f"{key}: " + ", ".join(f"{limb} {v:.3g}" for limb, v in s[key].items()))
    print(f"roll: {s['limit_cycle']}, relative spread {s['roll_return_spread']:.3g}, multiplier "
          f"{s['roll_return_multiplier']:.3g}"
          + (f" ({s['reasons']['limit_cycle']})" if s["reasons"]["limit_cycle"] else ""))


if __name__ == "__main__":
    main()

"""Where a study's final bests landed among the phase patterns, against a landscape's optimum.

    python benchmarks/islands_study.py STUDY_EXPORT --optimum X Y [--pair OTHER_EXPORT] [--out FILE]

STUDY_EXPORT is what `mjx-infant study SWEEP --export DIR` wrote (study.json, points/*/summary.json).
Per seed: the final best's commanded footfall lags (x = RA - LA, y = RL - LA, cycles; LL mirrors
them), the island pattern it lies nearest to (of its run's `anneal.islands`, placed on its own
start), its commanded distance to the optimum (x, y) (the larger of the two circular differences),
the stage whose best first lay off the start's own pattern (by more than 1/16 cycle), its
contacts in the study's 10 s evaluation (Hildebrand's name, D, hind duty, stride CV, fall) and its
common score against the study's `--compare` set, and its score on the landscape's footing
(`mjx-infant landscape`'s: U under the efficient stage's weights without the eye term, 8 fresh
rollouts of the training length on the landscape's keys), to set beside the landscape's cells,
with the same score of the best it held at the end of the `efficient` stage (whose weights the
landscape uses: what the later stages, the bipedal one's eye term among them, cost the crawl), and,
where `mjx-infant analyze` ran on the point before the export, each knee's mean clearance in swing
over that re-simulation (gait_metrics.json; "-" for a knee without a whole stride). The
share of seeds within 1/8 cycle of the optimum and the two scores' medians close each arm; with
`--pair`, an export of a sweep of the same points that differs in one setting, so does the paired
comparison of the final bests' landscape's U, seed for seed (twins share every random number
until the setting first acts).
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import yaml

from mjx_infant import experiment
from mjx_infant.analysis import evaluation
from mjx_infant.control import patterns
from mjx_infant.jobs import landscape
from mjx_infant.optim import objective

from _table import Table


def lags(params: dict) -> np.ndarray:
    """(x, y, x + y): RA, RL and LL footfall lags after LA [cycles] of a params JSON."""
    g = params["gamma"]
    f = lambda limb: (g["left_arm"] - g[limb]) / (2 * math.pi)  # noqa: E731  (gamma_i = -2 pi f_i)
    return np.mod([f("right_arm"), f("right_leg"), f("left_leg")], 1.0)


def circ(a, b) -> np.ndarray:
    d = np.abs(np.mod(np.asarray(a) - np.asarray(b), 1.0))
    return np.minimum(d, 1.0 - d)


def gap(a: np.ndarray, x: float, y: float) -> float:
    return float(np.max(circ(a[:2], [x, y])))


def knees(point: Path) -> str:
    """Each knee's mean swing clearance [mm] from the point's `analyze` output, '-' without one."""
    f = point / "gait_metrics.json"
    if not f.is_file():
        return "-"
    clear = json.loads(f.read_text())["best"]["knee_clearance_mm"]
    return ", ".join("-" if clear[leg]["mean"] is None else f"{clear[leg]['mean']:.0f}" for leg in ("left_leg", "right_leg"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("export")
    ap.add_argument("--optimum", nargs=2, type=float, required=True, metavar=("X", "Y"))
    ap.add_argument("--pair", default=None, metavar="OTHER_EXPORT",
                    help="an export of the same points with one setting changed: the paired difference")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    out = Path(args.export)
    study = json.loads((out / "study.json").read_text())
    rows = {(r["arm"], str(r["seed"])): r for r in study["rows"] if r["which"] == "best"}
    scores = {(s["arm"], str(s["seed"])): s for s in study["scores"] if s["which"] == "best"}
    ref = [s for s in study["scores"] if s["which"] == "given"]
    ox, oy = args.optimum
    table = Table(f"{out}: final bests against the optimum x = {ox:g}, y = {oy:g} (D {100 * (0.5 - oy) % 100:g} % "
                  "on the symmetrical line)" + (f"; the compared set scores {ref[0]['score']:.3f}" if ref else ""), "",
                  "| arm | seed | commanded x, y | nearest island | to optimum | off the start from | contacts "
                  "| D % | hind duty % | stride CV | fell at s | score | vs compared | landscape's U "
                  "| landscape's U after `efficient` | knee clearance L, R [mm] |",
                  "|---|---|---|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    cache = {}
    near, land_u, paired = {}, {}, {}
    for point in sorted((out / "points").iterdir()):
        summary = json.loads((point / "summary.json").read_text())
        names = (yaml.safe_load((point / "config.yaml").read_text()).get("anneal") or {}).get("islands") or []
        arm, seed = point.name.split("_arm-")[-1], point.name.split("_")[0].split("-")[-1]
        best = lags(summary["best_params"])
        start = lags(summary["start_params"]) if "start_params" in summary else np.zeros(3)
        seeds = {n: (start[:2] if n == "start" else np.asarray(patterns.lags(n))) for n in names}
        island = min(seeds, key=lambda n: gap(best, *seeds[n])) if seeds else "-"
        off = next((st["stage"] for st in summary["stage_bests"]
                    if gap(lags(st["best_params"]), *start[:2]) > 1 / 16), "never")
        r, s = rows.get((arm, seed), {}), scores.get((arm, seed), {})
        d = gap(best, ox, oy)
        near.setdefault(arm, []).append(d <= 1 / 8 + 1e-9)
        vs = f"{s['score'] - ref[0]['score']:+.3f}" if s and ref else "-"
        num = lambda key, fmt: "-" if r.get(key) is None else format(r[key], fmt)  # noqa: E731
        cfg = experiment.load(point / "config.yaml")
        footing = landscape.footing(cfg)
        scales = objective.scales(cfg.objective, cfg.episode.seconds)
        space = experiment.space(cfg)
        land = evaluation.score(cfg, space.load(point / "best_params.json"), footing, scales, seed=1, cache=cache)
        efficient = next((st for st in summary["stage_bests"] if st["stage"] == "efficient"), None)
        land_e = None if efficient is None else evaluation.score(
            cfg, space.from_json(efficient["best_params"], f"{point}/summary.json"), footing, scales, seed=1,
            cache=cache)
        land_u.setdefault(arm, []).append((land["score"], math.nan if land_e is None else land_e["score"]))
        if args.pair:
            twin = Path(args.pair) / "points" / point.name
            if not twin.is_dir():
                raise SystemExit(f"--pair {args.pair}: no point {point.name} (pair exports of the same sweep design)")
            t_cfg = experiment.load(twin / "config.yaml")
            t_land = evaluation.score(t_cfg, experiment.space(t_cfg).load(twin / "best_params.json"), footing, scales,
                                      seed=1, cache=cache)
            paired.setdefault(arm, []).append(land["score"] - t_land["score"])
        table.row(f"| {arm} | {seed} | {best[0]:.2f}, {best[1]:.2f} | {island} | {d:.3f} | {off} | "
                  f"{r.get('hildebrand', r.get('gait', '-'))} | {num('diagonality_percent', '.0f')} | "
                  f"{num('hind_duty_percent', '.0f')} | {num('stride_period_cv_max', '.2f')} | "
                  f"{num('fall_time_s', '.1f')} | {s.get('score', math.nan):.3f} | {vs} | "
                  f"{land['score']:.3f} ± {land['score_sd']:.3f} | "
                  + ("-" if land_e is None else f"{land_e['score']:.3f} ± {land_e['score_sd']:.3f}")
                  + f" | {knees(point)} |")
    for arm, hits in near.items():
        final, after = np.asarray(land_u[arm]).T
        table.row(f"\n{arm}: {sum(hits)} / {len(hits)} final bests command phases within 1/8 cycle of the optimum; "
                  f"landscape's U median {np.median(final):.3f} for the final bests, {np.nanmedian(after):.3f} for "
                  f"the bests after `efficient` ({int(np.sum(after < final))} / {len(hits)} better there)."
                  + ("" if arm not in paired else
                     f" Paired with {args.pair}: lower in {int(np.sum(np.asarray(paired[arm]) < 0))} / {len(hits)}, "
                     f"equal in {int(np.sum(np.asarray(paired[arm]) == 0))}, median change "
                     f"{np.median(paired[arm]):+.3f} U."))
    table.append_to(args.out)


if __name__ == "__main__":
    main()

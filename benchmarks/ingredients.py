"""The ingredients' rows: what each landscape on the symmetrical line says about where the
objective peaks, one row per landscape folder.

    python benchmarks/ingredients.py LABEL=LANDSCAPE_DIR ... [--out FILE] [--json FILE]

Each LANDSCAPE_DIR is a finished `mjx-infant landscape ... --line N --searches K` folder (its
report written). Per row: the setting (the landscape's --set and --start-set beyond the first
row's); the cycle and the nominal duty factor 1 - swing / period; the peak of the line by command
(its D, U mean ± between-search SD); the line's second cell and U(D = 50), each as its difference
from U(peak) ± the standard error of that difference of means; the peak's searches' contacts (D,
and the share that follow the command); their measured hind duty factor; Cartmill, Lemelin &
Schmitt's support-optimal D at their measured fore and hind duty (`hildebrand.support_optimal`: LS
lateral couplets S_hind - 50, LS diagonal couplets 100 - S_fore, DS diagonal couplets S_hind; –
where that D leaves its band); their speed and Froude number v^2 / (g h), with h the hips' height
in the crawl posture at rest; and the search's wall time (the sweep's, from each point's
summary.json; – where only the report was kept).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import mujoco
import numpy as np

from mjx_infant import experiment
from mjx_infant.analysis import hildebrand
from mjx_infant.analysis.landscape import on_line
from mjx_infant.jobs.runfolder import SweepFolder

from _table import Table

G = 9.81


def hip_height(cfg) -> float:
    """[m] the mean height of the two thighs' origins (the hips) in the crawl posture at rest."""
    inf = experiment.build(cfg)
    data = mujoco.MjData(inf.model)
    data.qpos[:] = inf.qpos0
    mujoco.mj_forward(inf.model, data)
    return float(np.mean([data.xpos[inf.model.body(f"{s}_thigh").id, 2] for s in ("l", "r")]))


def _num(x: float, digits: int) -> str:
    return "–" if math.isnan(x) else f"{x:.{digits}f}"


def search_wall(sweep_dir: Path) -> float | None:
    """[s] the longest point's develop wall time, None where the sweep folder was not kept (a copy
    of the report alone)."""
    if not (sweep_dir / "sweep.json").exists():
        return None
    sweep = SweepFolder(sweep_dir)
    return max(sweep.run_folder(e).summary().get("wall_seconds") or 0.0 for e in sweep.index()["points"])


def row(label: str, folder: Path, base_settings: set[str]) -> tuple[str, dict]:
    plan = json.loads((folder / "landscape.json").read_text())
    scores = json.loads((folder / "landscape_scores.json").read_text())
    summ = scores["summary"]["r1"]
    cfg = experiment.load(plan["config"], plan["overrides"])
    wall = search_wall(folder / "sweep")
    settings = [f"--set {o}" for o in plan["overrides"]] + [f"--start-set {k}={v:g}"
                                                            for k, v in plan.get("start_set", {}).items()]
    own = [s for s in settings if s not in base_settings] or ["(the project's settings)"]
    peak = summ["peak"]
    cells = {c["cell"]: c for c in summ["cells"]}
    trot = next(c for c in summ["cells"] if abs(c["d_commanded"] - 50.0) < 1e-9 and on_line(c))
    pk = cells[peak["cell"]]
    n = len(pk["scores"])
    se = math.sqrt((pk["sd"] ** 2 + trot["sd"] ** 2) / n)
    line_cells = sorted(filter(on_line, summ["cells"]), key=lambda c: c["mean"])
    second = line_cells[1]
    se2 = math.sqrt((pk["sd"] ** 2 + second["sd"] ** 2) / n)
    pts = [p for p in scores["points"] if p["cell"] == peak["cell"]]
    duty = [p["hind_duty_percent"] for p in pts if p["hind_duty_percent"] is not None]
    fore = [100 * np.mean(p["duty_factor"][:2]) for p in pts if None not in p["duty_factor"][:2]]
    optimal = {k: float(v) for k, v in hildebrand.support_optimal(
        np.median(duty) if duty else math.nan, np.median(fore) if fore else math.nan).items()}
    speeds = [p["speed"] for p in pts if p.get("speed") is not None]
    h = hip_height(cfg)
    v = float(np.mean(speeds)) if speeds else math.nan
    nominal = 1.0 - cfg.cpg.swing_duration / cfg.cpg.period
    d_contacts = ", ".join("–" if d is None else f"{d:.0f}" for d in peak["contacts_d"])
    line = (f"| {label} | {'; '.join(own)} | {cfg.cpg.period:g} | {nominal:.2f} | {peak['d_commanded']:g} | "
            f"{peak['mean']:.2f} ± {peak['sd']:.2f} | D {second['d_commanded']:g}: {second['mean'] - peak['mean']:.2f} ± "
            f"{se2:.2f} | {peak['trot_gap']:.2f} ± {se:.2f} | {d_contacts} | "
            f"{pk['follows']:.2f} | {_num(np.median(duty) if duty else math.nan, 0)} | {' / '.join(_num(d, 0) for d in optimal.values())} | {_num(v, 3)} | {_num(v * v / (G * h), 3)} | "
            f"{'–' if wall is None else f'{wall / 60:.1f}'} |")
    return line, {"label": label, "folder": str(folder), "settings": own, "period": cfg.cpg.period,
                  "nominal_duty": nominal, "peak": peak, "second": {"cell": second["cell"], "gap": second["mean"] - peak["mean"],
                                                            "gap_se": se2}, "trot_gap": peak["trot_gap"], "trot_gap_se": se,
                  "hind_duty_percent": duty, "fore_duty_percent": fore,
                  "support_optimal_d": {k: None if math.isnan(v) else v for k, v in optimal.items()}, "speed": v if speeds else None, "hip_height": h,
                  "froude": v * v / (G * h) if speeds else None,
                  "wall_s": wall, "ranking": summ["ranking"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("rows", nargs="+", metavar="LABEL=LANDSCAPE_DIR")
    ap.add_argument("--out", default=None, help="append the table to this markdown file")
    ap.add_argument("--json", default=None, help="write every row's numbers to this JSON file")
    args = ap.parse_args()
    pairs = [r.split("=", 1) for r in args.rows]
    if any(len(p) != 2 for p in pairs):
        ap.error("each row is LABEL=LANDSCAPE_DIR")
    first = json.loads((Path(pairs[0][1]) / "landscape.json").read_text())
    base = set(f"--set {o}" for o in first["overrides"]) | {f"--start-set {k}={v:g}"
                                                           for k, v in first.get("start_set", {}).items()}
    t = Table(f"`python benchmarks/ingredients.py {' '.join(sys.argv[1:])}`", "",
              "| row | setting | cycle [s] | nominal duty | peak D by command [%] | U(peak) ± SD | "
              "the line's second: its U − U(peak) ± SE | U(D 50) − U(peak) ± SE | peak's contacts' D [%] | follows | hind duty [%] | "
              "support-optimal D: LS LC / LS DC / DS DC [%] | speed [m/s] | Froude | search wall [min] |",
              "|---|---|---:|---:|---:|---:|---|---:|---|---:|---:|---|---:|---:|---:|")
    out = []
    for label, folder in pairs:
        line, data = row(label, Path(folder), base)
        t.row(line)
        out.append(data)
    t.append_to(args.out)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()

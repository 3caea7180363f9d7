"""The phase landscape's report: each cell's re-tuned best scored, and its contacts named.

For every point of the landscape's sweep (a cell of the phase grid at one progress:power ratio,
`jobs.landscape`), its final best is
- scored: the common score (U under the search's own weights, `evaluation.score`: the mean over
  `keys` fresh rollouts of the training length, its SD and the share that fell);
- watched: one rollout of `seconds` with traces, whose contacts the gait analysis reads: the lag
  of each limb's touch-down after the left arm's, Hildebrand's D, the duty factors, touch-downs
  per limb per pacemaker cycle and the gait's name. A cell is "as commanded" when every lag is
  within `analysis.phase_tol` of the commanded one and every limb touches down once per cycle
  (0.8-1.25 per cycle); tuned gains can make a limb land twice, or at another phase.

Writes landscape.md (per ratio: the primary gaits, the winner and runner-up with the gap in units
of its standard error, and the whole grid), landscape_scores.json, landscape.png and
landscape_hildebrand.png (each cell's contacts on Hildebrand's diagram, coloured by its score).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from mjx_infant import experiment
from mjx_infant.analysis import evaluation, figures, gait
from mjx_infant.analysis.evaluation import finite_or_none
from mjx_infant.errors import UsageError
from mjx_infant.jobs import landscape, simulate
from mjx_infant.jobs.runfolder import SweepFolder
from mjx_infant.optim import objective

SHORT = {"trot": "T", "pace": "P", "lateral-sequence walk": "LS", "diagonal-sequence walk": "DS",
         "bound/gallop": "B", "irregular": "irr"}
PER_CYCLE = (0.8, 1.25)  # touch-downs per limb per pacemaker cycle that count as one


def _circ(a, b) -> float:
    return abs((a - b + 0.5) % 1.0 - 0.5)


def contacts(traces: dict, fell: bool, cfg, commanded) -> dict:
    """What one rollout's contacts do, against the commanded footfall lags (RA, LL, RL after LA)."""
    a = cfg.analysis
    s = gait.summarize(traces, a, fell=fell)
    lags = [float(v) for v in np.asarray(s["phase"])[0, 1:]]
    per_cycle = [cfg.cpg.period / v if np.isfinite(v) and v > 0 else math.nan for v in s["stride_period_s"].values()]
    agrees = (not fell and all(np.isfinite(lags)) and all(_circ(m, c) <= a.phase_tol for m, c in zip(lags, commanded))
              and all(PER_CYCLE[0] <= v <= PER_CYCLE[1] for v in per_cycle))
    return {"gait": "fell" if fell else s["gait"], "hildebrand": "fell" if fell else s["hildebrand"],
            "hind_duty_percent": finite_or_none(s["hind_duty_percent"]),
            "diagonality_percent": finite_or_none(s["diagonality_percent"]),
            "lags": [finite_or_none(v) for v in lags], "touchdowns_per_cycle": [finite_or_none(v) for v in per_cycle],
            "duty_factor": [finite_or_none(v) for v in s["duty_factor"].values()], "as_commanded": bool(agrees)}


def evaluate(folder: Path, keys: int = evaluation.SCORE_KEYS, seconds: float = 10.0, seed: int = 0) -> list[dict]:
    """One row per point: cell, ratio, score, SD, standard error, fell share, and `contacts`."""
    import jax

    plan = landscape.read_plan(folder)
    by_name = {c["name"]: c for c in plan["cells"]}
    sw = SweepFolder(folder / "sweep")
    rows, cache = [], {}
    for entry in sw.index()["points"]:
        run = sw.run_folder(entry)
        if not run.best_params_file.is_file():
            raise UsageError(f"{run.path} has no {run.best_params_file.name}: resume the landscape first")
        cfg = run.load_config()
        params = experiment.space(cfg).load(run.best_params_file)
        s = evaluation.score(cfg, params, evaluation.final_weights(cfg), objective.scales(cfg.objective), keys,
                             seed + 1, cache)
        sim = simulate.simulator(cfg, seconds, traces=True, cache=cache)
        terms, traces = sim.many(simulate.stack([params]), jax.random.key(seed)[None])  # a batch of one
        tr = {k: v[0] for k, v in traces.items()}
        fell = bool(terms["fell"][0] | terms["nonfinite"][0])
        cell = by_name[entry["labels"]["cell"]]
        commanded = landscape.footfalls(cell["x"], cell["y"])[1:]
        rows.append({"cell": cell["name"], "i": cell["i"], "j": cell["j"], "named": cell["gait"],
                     "ratio": entry["labels"]["ratio"], **s, "score_se": s["score_sd"] / math.sqrt(keys),
                     "commanded": list(commanded), **contacts(tr, fell, sim.cfg, commanded)})
    return rows


def _fmt_score(r) -> str:
    return f"{r['score']:.2f} ± {r['score_se']:.2f}"


def _ratio_section(rows: list[dict], ratio: str, grid: int) -> list[str]:
    rs = sorted(rows, key=lambda r: r["score"])
    best, second = rs[0], rs[1] if len(rs) > 1 else None
    lines = [f"### progress:power ratio {ratio[1:]} × calibrated", "",
             "| pattern | cell | score ± SE | fell | contacts: gait (Hildebrand) | D [%] | lags RA, LL, RL [cycles] | "
             "touch-downs / cycle | as commanded | rank |", "|---|---|---:|---:|---|---:|---|---|---|---:|"]
    rank = {r["cell"]: k + 1 for k, r in enumerate(rs)}
    named = sorted((r for r in rows if r["named"]), key=lambda r: list(landscape.GAITS).index(r["named"]))
    extra = [r for r in (best, second) if r is not None and not r["named"]]
    for r in named + extra:
        label = r["named"] or ("best" if r is best else "runner-up")
        lags = ", ".join("–" if v is None else f"{v:.2f}" for v in r["lags"])
        per = ", ".join("–" if v is None else f"{v:.1f}" for v in r["touchdowns_per_cycle"])
        d = "–" if r["diagonality_percent"] is None else f"{r['diagonality_percent']:.0f}"
        lines.append(f"| {label} | {r['cell']} | {_fmt_score(r)} | {r['fell_rate']:.2f} | {r['hildebrand']} | {d} | {lags} | "
                     f"{per} | {'yes' if r['as_commanded'] else 'no'} | {rank[r['cell']]}/{len(rs)} |")
    if second:
        z = (second["score"] - best["score"]) / math.hypot(best["score_se"], second["score_se"])
        lines += ["", f"Winner {best['cell']} ({best['named'] or 'unnamed'}; its contacts: {best['gait']}) by "
                      f"{second['score'] - best['score']:.2f} U over the runner-up {second['cell']} "
                      f"({z:.1f} standard errors)."]
    for name in ("trot", "diagonal-sequence walk"):
        r = next((r for r in rows if r["named"] == name), None)
        if r is not None and r is not best:
            z = (r["score"] - best["score"]) / math.hypot(best["score_se"], r["score_se"])
            lines.append(f"The {name} cell {r['cell']} ranks {rank[r['cell']]}/{len(rs)}, "
                         f"{r['score'] - best['score']:.2f} U ({z:.1f} SE) behind the winner.")
    lines += ["", f"Every cell: score (contact gait); columns x = RA − LA, rows y = RL − LA, in 1/{grid} of a "
                  "cycle; columns past 1/2 are the mirror images (x → −x) of the searched ones.", "",
              "| y \\ x | " + " | ".join(f"{i}/{grid}" for i in range(grid)) + " |", "|---|" + "---:|" * grid]
    cell = {(r["i"], r["j"]): r for r in rows}
    for j in range(grid):
        out = []
        for i in range(grid):
            r = cell[(landscape.mirror(i, grid), j)]
            out.append(f"{r['score']:.2f} ({SHORT.get(r['gait'], r['gait'])})")
        lines.append(f"| {j}/{grid} | " + " | ".join(out) + " |")
    return lines + [""]


def _figure(path: Path, rows: list[dict], ratios: list[str], grid: int) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(ratios), figsize=(4.6 * len(ratios), 4.4), squeeze=False)
    for ax, ratio in zip(axes[0], ratios):
        cell = {(r["i"], r["j"]): r for r in rows if r["ratio"] == ratio}
        z = np.array([[cell[(landscape.mirror(i, grid), j)]["score"] for i in range(grid)] for j in range(grid)])
        im = ax.imshow(z, origin="lower", cmap="viridis_r", extent=(-0.5 / grid, 1 - 0.5 / grid, -0.5 / grid, 1 - 0.5 / grid))
        for i in range(grid):
            for j in range(grid):
                r = cell[(landscape.mirror(i, grid), j)]
                mark = SHORT.get(r["gait"], "x") + ("" if r["as_commanded"] else "*")
                ax.text(i / grid, j / grid, mark, ha="center", va="center", fontsize=7,
                        color="white" if r["fell_rate"] < 0.5 else "red")
        for name, (x, y) in landscape.GAITS.items():
            ax.add_patch(plt.Rectangle((x - 0.5 / grid, y - 0.5 / grid), 1 / grid, 1 / grid, fill=False, lw=1.5,
                                       ec="orange"))
        ax.set_title(f"progress:power {ratio[1:]} × calibrated")
        ax.set_xlabel("RA − LA footfall [cycles]")
        ax.set_ylabel("RL − LA footfall [cycles]")
        fig.colorbar(im, ax=ax, shrink=0.8, label="score U (lower is better)")
    fig.suptitle("Phase landscape: re-tuned gains per pattern; text: what the contacts do "
                 "(x: the 10 s rollout fell, * not as commanded, red: ≥ half the scored rollouts fell; boxes: primary gaits)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _hildebrand_figure(path: Path, rows: list[dict], ratios: list[str], tol: float) -> None:
    """Each cell's contacts (its 10 s rollout) on Hildebrand's diagram, a panel per ratio, coloured by
    the cell's score; crosses where the contacts are irregular, the winner ringed. Cells whose rollout
    fell, or that have no duty or D, are counted, not drawn."""
    plt = figures.pyplot()
    fig, axes = plt.subplots(1, len(ratios) + 1, figsize=(5.4 * len(ratios) + 3.6, 5.6), squeeze=False,
                             gridspec_kw={"width_ratios": [2.3] * len(ratios) + [1.4]})
    handles = []
    for ax, ratio in zip(axes[0], ratios):
        rs = [r for r in rows if r["ratio"] == ratio]
        shown = [r for r in rs if r["gait"] != "fell" and r["hind_duty_percent"] is not None
                 and r["diagonality_percent"] is not None]
        handles = figures.hildebrand_axes(ax, tol, figures.duty_range([r["hind_duty_percent"] for r in shown]))
        x, y, u = (np.array([r[k] for r in shown], float) for k in ("hind_duty_percent", "diagonality_percent",
                                                                      "score"))
        regular = np.array([r["gait"] != "irregular" for r in shown], bool)
        norm = dict(cmap="viridis_r", vmin=min(r["score"] for r in rs), vmax=max(r["score"] for r in rs))
        im = ax.scatter(x[regular], y[regular], c=u[regular], s=50, marker="o", ec="k", lw=0.5, zorder=4, **norm)
        ax.scatter(x[~regular], y[~regular], c=u[~regular], s=45, marker="X", lw=0.3, ec="k", zorder=4, **norm)
        best = min(rs, key=lambda r: r["score"])
        if best in shown:
            ax.scatter(best["hind_duty_percent"], best["diagonality_percent"], s=220, facecolor="none", ec="red",
                       lw=1.6, zorder=5)
        ax.set_title(f"progress:power {ratio[1:]} × calibrated: {len(shown)} of {len(rs)} cells drawn\n"
                     f"(winner {best['cell']}{' ringed' if best in shown else ', not drawn'}; its contacts: "
                     f"{best['hildebrand']})", fontsize=9)
        fig.colorbar(im, ax=ax, shrink=0.85, label="score U (lower is better)")
    handles += [ax.scatter([], [], s=50, marker="o", color="0.6", ec="k", lw=0.5, label="regular contacts (named)"),
                ax.scatter([], [], s=45, marker="X", color="0.6", ec="k", lw=0.3, label="irregular contacts"),
                ax.scatter([], [], s=220, facecolor="none", ec="red", lw=1.6, label="the ratio's best score")]
    figures.hildebrand_legend(axes[0][-1], handles)
    fig.suptitle("Phase landscape on Hildebrand's diagram: each cell's re-tuned best, its contacts' hindlimb duty "
                 "and D (not its commanded pattern)", fontsize=10)
    figures.save_figure(fig, path)


def report(folder: str | Path, keys: int = evaluation.SCORE_KEYS, seconds: float = 10.0) -> Path:
    folder = Path(folder)
    plan = landscape.read_plan(folder)
    rows = evaluate(folder, keys, seconds)
    ratios = [landscape.ratio_label(r) for r in plan["ratios"]]
    sw = SweepFolder(folder / "sweep")
    cfg = sw.run_folder(sw.index()["points"][0]).load_config()
    n = cfg.anneal.population
    per_it = n * 2 + 2 * cfg.anneal.best_evals
    lines = ["# Phase landscape", "",
             f"`mjx-infant landscape {plan['config']} --out {folder} --grid {plan['grid']} --ratios "
             f"{' '.join(f'{r:g}' for r in plan['ratios'])} --iterations {plan['iterations']}"
             + (f" --start {plan['start']}" if plan["start"] else "")
             + "".join(f" --set {o}" for o in plan.get("overrides", [])) + "`", "",
             f"Each cell: a gains-only search ({cfg.anneal.mode}, {n} members, {plan['iterations']} iterations, "
             f"{per_it} rollouts of {cfg.episode.seconds:g} s per iteration: {per_it * plan['iterations']} per cell) "
             f"from {plan['start'] or 'the middle of every bound'} with the cell's phases, under the "
             f"'{landscape.STAGE}' stage's weights; the progress scale divided by the ratio "
             f"(calibrated progress_ref {plan['calibrated']['progress_ref']:g} m, power_ref "
             f"{plan['calibrated']['power_ref']:g} J). Score: mean ± standard error over {keys} fresh rollouts; "
             f"contacts: one {seconds:g} s rollout after the {cfg.analysis.transient:g} s transient.", ""]
    for ratio in ratios:
        lines += _ratio_section([r for r in rows if r["ratio"] == ratio], ratio, plan["grid"])
    md = folder / "landscape.md"
    md.write_text("\n".join(lines))
    (folder / "landscape_scores.json").write_text(json.dumps(rows, indent=2) + "\n")
    _figure(folder / "landscape.png", rows, ratios, plan["grid"])
    _hildebrand_figure(folder / "landscape_hildebrand.png", rows, ratios, cfg.analysis.phase_tol)
    return md

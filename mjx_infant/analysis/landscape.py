"""The phase landscape's report: each cell's re-tuned bests scored, and their contacts named.

For every point of the landscape's sweep (a cell of the phase grid or line, one search, one
progress:power ratio, `jobs.landscape`), its final best is
- scored: the common score (U under the search's own weights, `evaluation.score`: the mean over
  `keys` fresh rollouts of the training length, its SD and the share that fell), and so is the
  best it held at half the budget (iteration iterations/2 - 1 of its metrics.jsonl), on the same keys;
- watched: one rollout of `seconds` with traces, whose contacts the gait analysis reads: the lag
  of each limb's touch-down after the left arm's, Hildebrand's D, the duty factors, touch-downs
  per limb per pacemaker cycle, the gait's name and the forward speed (m/s over the rollout). A
  point is "as commanded" when every lag is within `analysis.phase_tol` of the commanded one and
  every limb touches down once per cycle (0.8-1.25 per cycle); tuned gains can make a limb land
  twice, or at another phase. It "follows the command" (the stricter rule the line's report
  counts) when every limb lands within `FOLLOW_PER_CYCLE` of once per cycle, every stride-period
  CV is below `FOLLOW_CV` and the contacts' D is within `FOLLOW_D` of the commanded D
  (`departure` says which part fails).

`summarise` pools the searches of each cell: the mean score and the between-search SD at full and
at half budget, the cells ranked by each, the peak of the symmetrical gaits (x = 1/2) by command
and by contacts, and whether the trot (D 50) is within the peak's SD.

Writes landscape.md (per ratio: the cells' means ± SD at both budgets, the rankings and the peak;
on the grid also the primary gaits, the winner and runner-up with the gap in units of its standard
error, and the whole grid), landscape_scores.json (every point, and the summary), landscape.png
(the grid's scores, or the line's mean ± SD against D) and landscape_hildebrand.png (each point's
contacts on Hildebrand's diagram, coloured by its score).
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
from mjx_infant.optim import development, objective

SHORT = {"trot": "T", "pace": "P", "lateral-sequence walk": "LS", "diagonal-sequence walk": "DS",
         "bound/gallop": "B", "irregular": "irr"}
PER_CYCLE = (0.8, 1.25)  # touch-downs per limb per pacemaker cycle that count as one
FOLLOW_PER_CYCLE = 0.15  # `departure`: touch-downs per limb per cycle within this of 1
FOLLOW_CV = 0.1  # `departure`: every limb's stride-period CV below this
FOLLOW_D = 1 / 16  # `departure`: cycles between the contacts' D and the commanded one (a step of the 16-line)
TOP = 3  # the top cells whose order the half- and full-budget rankings compare
_EDGE = 1e-9  # a value on a `departure` bound counts as within it, whatever the float rounding


def _circ(a, b) -> float:
    return abs((a - b + 0.5) % 1.0 - 0.5)


def contacts(traces: dict, fell: bool, cfg, commanded) -> dict:
    """What one rollout's contacts do, against the commanded footfall lags (RA, LL, RL after LA)."""
    a = cfg.analysis
    s = gait.summarize(traces, a, fell=fell)
    lags = [float(v) for v in np.asarray(s["phase"])[0, 1:]]
    cv = max(s["stride_period_cv"].values())  # NaN when any limb's is
    per_cycle = [cfg.cpg.period / v if np.isfinite(v) and v > 0 else math.nan for v in s["stride_period_s"].values()]
    agrees = (not fell and all(np.isfinite(lags)) and all(_circ(m, c) <= a.phase_tol for m, c in zip(lags, commanded))
              and all(PER_CYCLE[0] <= v <= PER_CYCLE[1] for v in per_cycle))
    return {"gait": "fell" if fell else s["gait"], "hildebrand": "fell" if fell else s["hildebrand"],
            "hind_duty_percent": finite_or_none(s["hind_duty_percent"]),
            "diagonality_percent": finite_or_none(s["diagonality_percent"]),
            "lags": [finite_or_none(v) for v in lags], "touchdowns_per_cycle": [finite_or_none(v) for v in per_cycle],
            "duty_factor": [finite_or_none(v) for v in s["duty_factor"].values()],
            "stride_cv_max": finite_or_none(cv), "as_commanded": bool(agrees)}


def departure(c: dict, d_commanded: float) -> str | None:
    """How contacts `c` (`contacts`' dict) depart from a command of diagonality `d_commanded` [%]:
    None when they follow it (one touch-down per limb per cycle, each within `FOLLOW_PER_CYCLE` of
    1; every stride CV below `FOLLOW_CV`; D within `FOLLOW_D` cycles of the command), else "fell",
    "irregular" (a limb lands more or less often, a stride CV too large, or no D) or "other D" (regular
    steps at another diagonality)."""
    per, cv, d = c["touchdowns_per_cycle"], c["stride_cv_max"], c["diagonality_percent"]
    if c["gait"] == "fell":
        return "fell"
    if (not all(v is not None and abs(v - 1.0) <= FOLLOW_PER_CYCLE + _EDGE for v in per)
            or cv is None or cv >= FOLLOW_CV or d is None):
        return "irregular"
    return None if _circ(d / 100.0, d_commanded / 100.0) <= FOLLOW_D + _EDGE else "other D"


def evaluate(folder: Path, keys: int = evaluation.SCORE_KEYS, seconds: float = 10.0, seed: int = 0) -> list[dict]:
    """One row per point: cell, search, ratio, score, SD, standard error, fell share, the score of the
    half-budget best (`score_half`, None for a 1-iteration search), `contacts` and `departure`."""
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
        space = experiment.space(cfg)
        params = space.load(run.best_params_file)
        weights, scales = evaluation.final_weights(cfg), objective.scales(cfg.objective, cfg.episode.seconds)
        s = evaluation.score(cfg, params, weights, scales, keys, seed + 1, cache)
        half = plan["iterations"] // 2 - 1  # the iteration whose best has spent half the budget
        s_half = None
        if half >= 0:
            held = space.from_json(run.metrics()[half]["best_params"], f"{run.metrics_file} iteration {half}")
            s_half = evaluation.score(cfg, held, weights, scales, keys, seed + 1, cache)["score"]
        sim = simulate.simulator(cfg, seconds, traces=True, cache=cache)
        terms, traces = sim.many(simulate.stack([params]), jax.random.key(seed)[None])  # a batch of one
        tr = {k: v[0] for k, v in traces.items()}
        fell = bool(terms["fell"][0] | terms["nonfinite"][0])
        cell = by_name[entry["labels"]["cell"]]
        commanded = landscape.footfalls(cell["x"], cell["y"])[1:]
        c = contacts(tr, fell, sim.cfg, commanded)
        d_commanded = landscape.commanded_d(cell["x"], cell["y"])
        rows.append({"cell": cell["name"], **{k: cell[k] for k in ("i", "j", "d") if k in cell}, "x": cell["x"],
                     "named": cell["gait"], "search": entry["labels"].get("search", "s0"),
                     "ratio": entry["labels"]["ratio"], **s, "score_se": s["score_sd"] / math.sqrt(keys),
                     "score_half": s_half, "commanded": list(commanded), "d_commanded": d_commanded, **c,
                     "speed": None if fell else float(terms["forward"][0]) / seconds,
                     "departure": departure(c, d_commanded)})
    return rows


def _mean_sd(values: list) -> tuple[float | None, float | None]:
    """The mean and the between-search SD (ddof 1; None for one search); (None, None) if any is None."""
    if not values or any(v is None for v in values):
        return None, None
    return float(np.mean(values)), float(np.std(values, ddof=1)) if len(values) > 1 else None


def summarise(rows: list[dict]) -> dict:
    """Per ratio label: `cells` (per cell, in the rows' order: its searches' scores at full and at half
    budget, their mean and SD, the share of searches that follow the command and each one's
    `departure`, the contacts' D and names),
    `ranking` and `ranking_half` (cell names by mean score, best first; the latter None without
    half-budget scores), `top_same` (whether the first `TOP` are the same in the same order), `winner`
    (the best cell), and `peak` (the best symmetrical gait, x = 1/2: its commanded D, its searches'
    contacts' D and whether they follow; the trot's mean minus the peak's, and whether it is within
    the peak's between-search SD), None without such a cell."""
    out = {}
    for ratio in dict.fromkeys(r["ratio"] for r in rows):
        by_cell: dict[str, list[dict]] = {}
        for r in rows:
            if r["ratio"] == ratio:
                by_cell.setdefault(r["cell"], []).append(r)
        cells = []
        for name, rs in by_cell.items():  # searches in the sweep's order
            mean, sd = _mean_sd([r["score"] for r in rs])
            mean_half, sd_half = _mean_sd([r["score_half"] for r in rs])
            cells.append({"cell": name, "named": rs[0]["named"], "x": rs[0]["x"], "d_commanded": rs[0]["d_commanded"],
                          "searches": [r["search"] for r in rs], "scores": [r["score"] for r in rs],
                          "mean": mean, "sd": sd, "scores_half": [r["score_half"] for r in rs],
                          "mean_half": mean_half, "sd_half": sd_half,
                          "follows": sum(r["departure"] is None for r in rs) / len(rs),
                          "departures": [r["departure"] for r in rs],
                          "contacts_d": [r["diagonality_percent"] for r in rs],
                          "contacts": [r["hildebrand"] for r in rs], "speeds": [r.get("speed") for r in rs]})
        ranking = [c["cell"] for c in sorted(cells, key=lambda c: c["mean"])]
        halves = all(c["mean_half"] is not None for c in cells)
        ranking_half = [c["cell"] for c in sorted(cells, key=lambda c: c["mean_half"])] if halves else None
        by_name = {c["cell"]: c for c in cells}
        line = [c for c in cells if on_line(c)]
        peak = None
        if line:
            best = min(line, key=lambda c: c["mean"])
            trot = next((c for c in line if abs(c["d_commanded"] - 50.0) < 1e-9), None)
            gap = None if trot is None else trot["mean"] - best["mean"]
            peak = {"cell": best["cell"], "d_commanded": best["d_commanded"], "mean": best["mean"], "sd": best["sd"],
                    "speeds": best["speeds"],
                    "contacts_d": best["contacts_d"], "contacts": best["contacts"], "follows": best["follows"],
                    "departures": best["departures"],
                    "trot_gap": gap,
                    "trot_within_sd": None if gap is None or best["sd"] is None else bool(gap <= best["sd"])}
        out[ratio] = {"cells": cells, "ranking": ranking, "ranking_half": ranking_half,
                      "top_same": None if ranking_half is None else ranking_half[:TOP] == ranking[:TOP],
                      "winner": by_name[ranking[0]]["cell"], "peak": peak}
    return out


def _fmt_score(r) -> str:
    return f"{r['score']:.2f} ± {r['score_se']:.2f}"


def _pm(mean, sd) -> str:
    return "–" if mean is None else f"{mean:.2f}" + ("" if sd is None else f" ± {sd:.2f}")


def on_line(c) -> bool:
    """Whether a cell lies on the symmetrical-gait line (x = RA - LA = 1/2)."""
    return abs(c["x"] - 0.5) < 1e-9


def _summary_section(summ: dict, ratio: str, iterations: int) -> list[str]:
    """The searches pooled per cell at one ratio: means ± SD at both budgets, rankings, the peak."""
    cells, rank, rank_half = summ["cells"], summ["ranking"], summ["ranking_half"]
    lines = [f"### progress:power ratio {ratio[1:]} × calibrated: each cell's searches", "",
             "| cell | pattern | commanded D [%] | U mean ± SD | rank | U at half budget | rank | searches' U | "
             "follows | contacts' D [%] | contacts |", "|---|---|---:|---:|---:|---:|---:|---|---:|---|---|"]
    for c in cells:
        half_rank = "–" if rank_half is None else f"{rank_half.index(c['cell']) + 1}"
        ds = ", ".join("–" if v is None else f"{v:.0f}" for v in c["contacts_d"])
        gone = [d for d in c["departures"] if d]
        lines.append(f"| {c['cell']} | {c['named'] or ''} | {c['d_commanded']:.2f} | {_pm(c['mean'], c['sd'])} | "
                     f"{rank.index(c['cell']) + 1} | {_pm(c['mean_half'], c['sd_half'])} | {half_rank} | "
                     f"{', '.join(f'{v:.2f}' for v in c['scores'])} | {c['follows']:.2f}"
                     f"{' (' + ', '.join(gone) + ')' if gone else ''} | {ds} | "
                     f"{'; '.join(c['contacts'])} |")
    lines += ["", f"Ranked by mean U at full budget ({iterations} iterations): {', '.join(rank)}."]
    if rank_half is None:
        lines.append("No half-budget ranking: a 1-iteration search has no half.")
    else:
        lines.append(f"At half budget (the best each search held at iteration {iterations // 2 - 1}): "
                     f"{', '.join(rank_half)}. The top {TOP} are "
                     + ("in the same order." if summ["top_same"] else
                        f"not in the same order: {', '.join(rank_half[:TOP])} at half budget, "
                        f"{', '.join(rank[:TOP])} at full budget."))
    peak = summ["peak"]
    by_name = {c["cell"]: c for c in cells}
    if peak is not None:
        ds = ", ".join("–" if v is None else f"{v:.0f}" for v in peak["contacts_d"])
        lines += ["", f"The symmetrical gaits peak at D = {peak['d_commanded']:g} % by command (cell {peak['cell']}, "
                      f"U {_pm(peak['mean'], peak['sd'])}); by contacts, its searches land at D = {ds} % "
                      f"({'; '.join(peak['contacts'])})."]
        if peak["trot_gap"] is None:
            lines.append("There is no D = 50 cell to compare.")
        elif peak["trot_gap"] == 0:
            lines.append("The peak is the trot cell (D = 50) itself.")
        else:
            verdict = ("no between-search SD (one search)" if peak["trot_within_sd"] is None else
                       "within" if peak["trot_within_sd"] else "beyond")
            lines.append(f"D = 50 scores {peak['trot_gap']:.2f} U worse than the peak: "
                         + (verdict if peak["trot_within_sd"] is None else
                            f"{verdict} the peak's between-search SD ({peak['sd']:.2f})") + ".")
        dep, n = peak["departures"], len(peak["departures"])
        if dep.count("irregular"):
            lines.append(f"**{dep.count('irregular')} of the peak cell's {n} searches step irregularly** (a limb "
                         f"lands off once per cycle by more than {FOLLOW_PER_CYCLE:g}, or a stride CV is "
                         f"{FOLLOW_CV:g} or more).")
        if dep.count("fell"):
            lines.append(f"**{dep.count('fell')} of the peak cell's {n} searches fell** in the contacts' rollout.")
        if dep.count("other D"):
            lines.append(f"{dep.count('other D')} of its {n} searches step regularly, but more than 1/16 cycle from "
                         "the commanded D.")
        lines.append(f"{dep.count(None)} of the peak cell's {n} searches follow the command.")
    winner = by_name[summ["winner"]]
    if not on_line(winner):
        lines.append(f"The best cell overall is {winner['cell']} ({winner['named'] or 'unnamed'}, "
                     f"U {_pm(winner['mean'], winner['sd'])}), off the symmetrical line.")
    return lines + [""]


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


def _line_figure(path: Path, summary: dict, ratios: list[str]) -> None:
    """Mean U ± between-search SD against the commanded D along the symmetrical line, one line per
    ratio (dashed: at half budget), hollow where fewer than half the searches follow the command;
    the cells off the line (pronk, bound) as their own markers to its right."""
    plt = figures.pyplot()
    fig, ax = plt.subplots(figsize=(8.5, 4.8))
    off_names = [c["cell"] for c in summary[ratios[0]]["cells"] if not on_line(c)]
    off_x = {n: 100.0 + 10.0 * (k + 1) for k, n in enumerate(off_names)}
    for k, ratio in enumerate(ratios):
        cells = summary[ratio]["cells"]
        line = sorted((c for c in cells if on_line(c)), key=lambda c: c["d_commanded"])
        color = f"C{k}"
        d = np.array([c["d_commanded"] for c in line])
        m = np.array([c["mean"] for c in line])
        ax.errorbar(d, m, yerr=[c["sd"] or 0.0 for c in line], color=color, marker="o", ms=6, capsize=3,
                    label=f"ratio {ratio[1:]}: mean ± SD over searches")
        if summary[ratio]["ranking_half"] is not None:
            ax.plot(d, [c["mean_half"] for c in line], color=color, ls="--", lw=1, alpha=0.6,
                    label=f"ratio {ratio[1:]}: at half budget")
        astray = np.array([c["follows"] < 0.5 for c in line], bool)
        ax.scatter(d[astray], m[astray], s=36, facecolor="white", ec=color, zorder=4)
        for c, marker in zip((c for c in cells if not on_line(c)), "s^vD"):
            ax.errorbar(off_x[c["cell"]], c["mean"], yerr=c["sd"] or 0.0, color=color, marker=marker, ms=7,
                        capsize=3, mfc="white" if c["follows"] < 0.5 else color)
    ax.set_xticks([*range(0, 101, 25), *off_x.values()], [*(str(v) for v in range(0, 101, 25)), *off_x])
    ax.axvline(50, color="0.7", lw=0.8, ls=":")
    ax.set_xlabel("commanded diagonality D [% of the cycle] (50: trot; 25 / 75: LS / DS singlefoot)")
    ax.set_ylabel("score U (lower is better)")
    ax.legend(fontsize=8)
    ax.set_title("Symmetrical-gait line: re-tuned gains per commanded D (hollow: fewer than half the searches "
                 "follow the command)", fontsize=9)
    figures.save_figure(fig, path)


def _hildebrand_figure(path: Path, rows: list[dict], ratios: list[str], tol: float) -> None:
    """Each point's contacts (its 10 s rollout: a cell's search) on Hildebrand's diagram, a panel per
    ratio, coloured by its score; crosses where the contacts are irregular, the winner ringed. Points
    whose rollout fell, or that have no duty or D, are counted, not drawn."""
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
        ax.set_title(f"progress:power {ratio[1:]} × calibrated: {len(shown)} of {len(rs)} points drawn\n"
                     f"(winner {best['cell']}{' ringed' if best in shown else ', not drawn'}; its contacts: "
                     f"{best['hildebrand']})", fontsize=9)
        fig.colorbar(im, ax=ax, shrink=0.85, label="score U (lower is better)")
    handles += [ax.scatter([], [], s=50, marker="o", color="0.6", ec="k", lw=0.5, label="regular contacts (named)"),
                ax.scatter([], [], s=45, marker="X", color="0.6", ec="k", lw=0.3, label="irregular contacts"),
                ax.scatter([], [], s=220, facecolor="none", ec="red", lw=1.6, label="the ratio's best score")]
    figures.hildebrand_legend(axes[0][-1], handles)
    fig.suptitle("Phase landscape on Hildebrand's diagram: each point's re-tuned best,\nits contacts' hindlimb duty "
                 "and D (not its commanded pattern)", fontsize=10)  # two lines: a one-ratio figure is narrow
    figures.save_figure(fig, path)


def report(folder: str | Path, keys: int = evaluation.SCORE_KEYS, seconds: float = 10.0) -> Path:
    folder = Path(folder)
    plan = landscape.read_plan(folder)
    rows = evaluate(folder, keys, seconds)
    ratios = [landscape.ratio_label(r) for r in plan["ratios"]]
    summary = summarise(rows)
    sw = SweepFolder(folder / "sweep")
    cfg = sw.run_folder(sw.index()["points"][0]).load_config()
    n = cfg.anneal.population
    per_it = development.rollouts_per_iteration(cfg.anneal)
    k = plan["searches"]
    lines = ["# Phase landscape", "", f"`{landscape.command(plan, folder)}`", "",
             f"Each cell: {k} independent {'search' if k == 1 else 'searches'} (seeds), each gains-only "
             f"({cfg.anneal.mode}, {n} members, {plan['iterations']} iterations, {per_it} rollouts of "
             f"{cfg.episode.seconds:g} s per iteration: {per_it * plan['iterations']} per search) "
             f"from {plan['start'] or 'the middle of every bound'} with the cell's phases, under the "
             f"'{landscape.STAGE}' stage's weights; the progress scale divided by the ratio "
             f"(calibrated progress_ref {plan['calibrated']['progress_ref']:g} m, power_ref "
             f"{plan['calibrated']['power_ref']:g} J). A search's score: mean ± standard error over {keys} fresh "
             f"rollouts; "
             f"contacts: one {seconds:g} s rollout after the {cfg.analysis.transient:g} s transient. A cell's U: the "
             f"mean over its searches ± their SD; at half budget, the best each search held after "
             f"{plan['iterations'] // 2} of its {plan['iterations']} iterations, on the same keys. Follows: the share of its searches whose "
             f"contacts land once per limb per cycle (within {FOLLOW_PER_CYCLE:g}), with every stride CV below "
             f"{FOLLOW_CV:g} and D within 1/16 cycle of the command.", ""]
    for ratio in ratios:
        lines += _summary_section(summary[ratio], ratio, plan["iterations"])
        if plan["grid"] is not None:
            lines += _ratio_section([r for r in rows if r["ratio"] == ratio], ratio, plan["grid"])
    md = folder / "landscape.md"
    md.write_text("\n".join(lines))
    (folder / "landscape_scores.json").write_text(json.dumps({"points": rows, "summary": summary}, indent=2) + "\n")
    if plan["grid"] is not None:
        _figure(folder / "landscape.png", rows, ratios, plan["grid"])
    else:
        _line_figure(folder / "landscape.png", summary, ratios)
    _hildebrand_figure(folder / "landscape_hildebrand.png", rows, ratios, cfg.analysis.phase_tol)
    return md

"""A study's report: the common final evaluation (`evaluation`) of a sweep whose points are arms x
seeds, with its statistics (`statistics`), written as study.json, study.md and figures, and the
study's small files exported.

Per arm: the success rate of the seeds' final bests with its 95 % Wilson interval, the same over
every chain, the speeds, and a two-sided Mann-Whitney U test of the seeds' speeds against the
reference arm's. Learning curves use one fixed common score for every arm and iteration: U of
the run's best point (its stored terms) under the weights of the reference arm's last stage.
Each stage's weighted terms (alpha tracking, beta progress, w power, the eye term and the
penalties, over the population's mean terms) show what the weights do in effect. The common
scores of the seeds' final bests and of parameter sets given with `compare` (e.g. the hand-set
crawl) say whether a gait the search did not find scores better than what it found (a search
failure) or worse (the objective prefers another gait).
"""
from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np

from mjx_infant.analysis import figures
from mjx_infant.analysis.evaluation import (CRAWL_DISTANCE, CRAWL_SECONDS, SCORE_KEYS, final_weights, points,
                                           reference_config)
from mjx_infant.analysis.statistics import arm_table
from mjx_infant.control.rollout import Terms
from mjx_infant.errors import UsageError
from mjx_infant.jobs.runfolder import RunFolder, SweepFolder
from mjx_infant.optim import objective

PHASES_MOVED = 0.02  # cycles: a final best whose relative phases moved less is still at the start's pattern


def development(folder: SweepFolder) -> dict:
    """Per arm, from each point's `summary.json`: how many final bests were crowned after the
    first stage, how many have phases (relative to the left arm's) moved from the start by at
    least PHASES_MOVED cycles, how many both, and how many stages crowned a new best."""
    out: dict = {}
    for p in points(folder):
        s = RunFolder(p.run_dir).summary()
        stages = s.get("stage_bests", [])
        if not stages:
            continue
        later = s["best_stage"] != s["stages"][0]
        moved = stages[-1]["moved"]["phases"] >= PHASES_MOVED
        a = out.setdefault(p.arm, {"seeds": 0, "after_first_stage": 0, "phases_moved": 0, "both": 0,
                                   "stages_improved": 0, "stages": 0})
        a["seeds"] += 1
        a["after_first_stage"] += later
        a["phases_moved"] += moved
        a["both"] += later and moved
        a["stages_improved"] += sum(st["beat_previous"] for st in stages[1:])
        a["stages"] += len(stages) - 1
    return out


def _terms(row: dict, name: str) -> Terms:
    """The objective's terms stored in a metrics row, `name` a format such as 'best_{}' or '{}_mean'
    (the terms U does not read are 0)."""
    used = ("tracking", "forward", "power", "eye_height", "fell", "nonfinite")
    return Terms(**{f: float(row[name.format(f)]) if f in used else 0.0 for f in Terms._fields})


def common_score(row: dict, final: objective.Weights, scales: objective.Scales) -> float:
    """U of a metrics row's best point (its stored terms) under the fixed weights `final`."""
    return float(objective.cost(_terms(row, "best_{}"), final, scales))


def contributions(metrics: list[dict], scales: objective.Scales, w: float) -> list[dict]:
    """Per stage (in order): the mean over its iterations of each weighted part of U
    (`objective.parts`), evaluated on the population's mean terms under that iteration's weights,
    and alpha's share of the tracking + progress part (what `alpha / w` becomes in effect)."""
    out = {}
    for m in metrics:
        wt = objective.Weights(alpha=m["alpha"], beta=m["beta"], w=w, eye=m["eye_weight"])
        parts = objective.parts(_terms(m, "{}_mean"), wt, scales)
        out.setdefault(m["stage_name"], []).append({k: float(v) for k, v in parts.items()})
    table = []
    for stage, rows in out.items():
        mean = {k: float(np.mean([r[k] for r in rows])) for k in objective.PARTS}
        a, b = abs(mean["tracking"]), abs(mean["progress"])
        table.append({"stage": stage, "iterations": len(rows), **mean,
                      "alpha_share": a / (a + b) if a + b > 0 else math.nan})
    return table


def unfinished(sweep_dir: str | Path, allow: bool = False) -> list[str]:
    """The points that stopped before their schedule's end, as 'name (iteration i of n)'; unless
    `allow`, any is refused (UsageError): their numbers would enter their arm's as if final. A
    failed point is a result, and a point without a summary is refused by `evaluation`."""
    folder = SweepFolder(sweep_dir)
    out = []
    for p in points(folder):
        s = RunFolder(p.run_dir).summary()
        if s and not s.get("finished") and s.get("status") != "failed":
            out.append(f"{p.name} (iteration {s.get('iterations_done', '?')} of {s.get('iterations_total', '?')})")
    if out and not allow:
        raise UsageError(f"{folder.path}: {len(out)} point(s) stopped before the end of their schedule: "
                         f"{', '.join(out)}; `mjx-infant resume {folder.path}` finishes them, or pass "
                         "--allow-unfinished to report them as unfinished")
    return out


def report(sweep_dir: str | Path, rows: list[dict], reference: str = "paper", score_rows=(),
           unfinished_points=()) -> Path:
    """Writes `study.json` (every row, the common scores and the tables), `study.md`,
    `study_curves.png`, `study_speeds.png` and `study_hildebrand.png` into the sweep folder; returns the
    markdown's path. `unfinished_points` (`unfinished`) are named at the top of both."""
    folder = SweepFolder(sweep_dir)
    ref_cfg = reference_config(folder, reference)
    pts = points(folder)
    arms = list(dict.fromkeys(p.arm for p in pts))
    final, scales = final_weights(ref_cfg), objective.scales(ref_cfg.objective, ref_cfg.episode.seconds)
    curves = {arm: [] for arm in arms}
    for p in pts:
        m = RunFolder(p.run_dir).metrics()
        curves[p.arm].append([common_score(r, final, scales) for r in m])
    contrib = {arm: contributions(RunFolder(next(p.run_dir for p in pts if p.arm == arm)).metrics(), scales,
                                  ref_cfg.objective.w) for arm in arms}
    table = arm_table(rows, reference, score_rows)
    dev = development(folder)
    out = folder.path / "study.json"
    out.write_text(json.dumps({"unfinished": list(unfinished_points),
                               "rows": rows, "scores": list(score_rows), "arms": table, "development": dev,
                               "contributions": contrib,
                               "final_weights": final._asdict(),
                               "scales": {k: float(v) for k, v in scales._asdict().items()}}, indent=1, default=_json))
    _curve_figure(folder.path / "study_curves.png", curves, [r for r in score_rows if r["which"] == "given"])
    _speed_figure(folder.path / "study_speeds.png", rows, arms)
    figures.fig_hildebrand({**{arm: [r for r in rows if r["arm"] == arm and r["which"] == "best"] for arm in arms},
                            **{f"{r['arm']} (given)": [r] for r in rows if r["which"] == "given"}},
                           folder.path / "study_hildebrand.png", ref_cfg.analysis.phase_tol,
                           "Hildebrand diagram: each seed's final best, per arm (10 s re-simulation)")
    md = folder.path / "study.md"
    warning = (f"**Unfinished** (stopped before the end of their schedule, reported as they stand): "
               f"{', '.join(unfinished_points)}.\n\n" if unfinished_points else "")
    md.write_text(warning + _markdown(table, contrib, final, rows, reference, score_rows, dev))
    return md


def export(sweep_dir: str | Path, dest: str | Path) -> list[Path]:
    """Copies the study's small files into `dest`: the sweep's own files, the study's outputs, and
    each point's config, summary (its stage bests), bests and, where `analyze` ran, its report,
    gait metrics and figures. Not the checkpoints, nor the per-iteration metrics.jsonl (most of
    a point's size; the sweep command regenerates them). Returns the files written."""
    folder, dest = SweepFolder(sweep_dir), Path(dest)
    names = ["sweep.yaml", "sweep.json", "summary.csv", "comparison.png", "study.json", "study.md",
             "study_curves.png", "study_speeds.png", "study_hildebrand.png"]
    out = []
    for name in names:
        if (folder.path / name).is_file():
            dest.mkdir(parents=True, exist_ok=True)
            out.append(Path(shutil.copy2(folder.path / name, dest / name)))
    for p in points(folder):
        run, to = RunFolder(p.run_dir), dest / "points" / p.name
        files = [run.config_file, run.summary_file, run.best_params_file, run.chains_best_file,
                 run.report_file, run.gait_metrics_file, *sorted(run.figures.glob("*.png"))]
        for f in files:
            if f.is_file():
                target = to / f.relative_to(run.path)
                target.parent.mkdir(parents=True, exist_ok=True)
                out.append(Path(shutil.copy2(f, target)))
    return out


def _json(v):
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return v.item()
    raise TypeError(type(v))


def _fmt(v, spec=".3g"):
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)


def _markdown(table, contrib, final, rows, reference, score_rows=(), dev=None) -> str:
    lines = [f"Common final evaluation: every seed's final best and every chain's best, re-simulated for the "
             f"same time from the same start. Crawls: forward at least {CRAWL_DISTANCE} m in {CRAWL_SECONDS:g} s "
             "without falling. Intervals: 95 % Wilson. p: two-sided Mann-Whitney U of the seeds' speeds against "
             f"the `{reference}` arm. Score: the seeds' median common score (below; lower is better), and p: "
             f"two-sided Wilcoxon signed-rank test of the seeds' scores against the `{reference}` arm's, paired by "
             "seed.", "",
             "| arm | seeds crawling | 95 % CI | chains crawling | 95 % CI | speed median [IQR] m/s | p | score | "
             "p | fell | limit cycles | gaits |", "|---|---:|---|---:|---|---|---:|---:|---:|---:|---:|---|"]
    for a in table:
        lines.append(f"| {a['arm']} | {a['crawl']} / {a['seeds']} | [{_fmt(a['crawl_ci'][0], '.2f')}, "
                     f"{_fmt(a['crawl_ci'][1], '.2f')}] | {a['chain_crawl']} / {a['chains']} | "
                     f"[{_fmt(a['chain_crawl_ci'][0], '.2f')}, {_fmt(a['chain_crawl_ci'][1], '.2f')}] | "
                     f"{_fmt(a['speed_median'])} [{_fmt(a['speed_iqr'][0])}, {_fmt(a['speed_iqr'][1])}] | "
                     f"{_fmt(a['p_vs_reference'], '.2g')} | {_fmt(a['score_median'])} | "
                     f"{_fmt(a['p_score_vs_reference'], '.2g')} | {a['fell']} | {a['limit_cycles']} | "
                     + ", ".join(f"{g} {n}" for g, n in a["gaits"].items()) + " |")
    if dev:
        lines += ["", "What the search moved, per arm: final bests crowned after the first stage (by the race on fresh "
                  f"rollouts), final bests whose phases moved at least {PHASES_MOVED} cycle from the start (relative "
                  "to the left arm's), both, and the stage changes after which a stage crowned a new best:", "",
                  "| arm | found after stage 1 | phases moved | both | stages that improved |", "|---|---:|---:|---:|---:|"]
        for arm, d in dev.items():
            lines.append(f"| {arm} | {d['after_first_stage']} / {d['seeds']} | {d['phases_moved']} / {d['seeds']} | "
                         f"{d['both']} / {d['seeds']} | {d['stages_improved']} / {d['stages']} |")
    lines += ["", "Each seed's final best:", "",
              "| arm | seed | crawls | forward in 5 s m | fell at s | gait | D % | stride CV | roll | speed m/s | CoT |",
              "|---|---|---|---:|---:|---|---:|---:|---|---:|---:|"]
    for r in rows:
        if r["which"] in ("best", "given"):
            lines.append(f"| {r['arm']} | {r['seed'] if r['which'] == 'best' else 'given'} | {'yes' if r['crawls'] else 'no'} | {r['forward_5s']:.3f} | "
                         f"{_fmt(r['fall_time_s'], '.2f')} | {r['gait']} | {_fmt(r['diagonality_percent'], '.0f')} | "
                         f"{_fmt(r['stride_period_cv_max'], '.2f')} | {r['limit_cycle']} | {_fmt(r['speed_m_per_s'])} | "
                         f"{_fmt(r['cost_of_transport'])} |")
    if score_rows:
        lines += ["", f"Common score: U under the final weights on fresh rollouts of the training length, mean and "
                  f"SD over {SCORE_KEYS} initial-state draws, and the fraction of them that fell (lower U is better):",
                  "", "| arm | seed | score | SD | fell |", "|---|---|---:|---:|---:|"]
        for r in score_rows:
            lines.append(f"| {r['arm']} | {r['seed'] if r['which'] == 'best' else 'given'} | {r['score']:.3f} | "
                         f"{r['score_sd']:.3f} | {r['fell_rate']:.2f} |")
    lines += ["", "Weighted terms of U per stage (means over the stage's iterations of the population's mean terms "
              "under that iteration's weights; `alpha share` = |tracking| / (|tracking| + |progress|), what "
              "alpha / w becomes in effect), first seed of each arm:", ""]
    for arm, stages in contrib.items():
        lines += [f"**{arm}**", "", "| stage | iterations | alpha tracking | beta progress | w power | eye | fall | "
                  "non-finite | alpha share |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for s in stages:
            lines.append(f"| {s['stage']} | {s['iterations']} | " + " | ".join(_fmt(s[k]) for k in objective.PARTS)
                         + f" | {_fmt(s['alpha_share'], '.2f')} |")
        lines.append("")
    lines.append(f"Learning curves (`study_curves.png`): U of each run's best point under the `{reference}` arm's "
                 f"last-stage weights (alpha {final.alpha:g}, beta {final.beta:g}, eye {final.eye:g}).")
    return "\n".join(lines) + "\n"


def _curve_figure(path: Path, curves: dict, given=()) -> None:
    plt = figures.pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for i, (arm, runs) in enumerate(curves.items()):
        n = min(len(c) for c in runs) if runs else 0
        if not n:
            continue
        y = np.asarray([c[:n] for c in runs])
        med, lo, hi = np.median(y, 0), np.percentile(y, 25, 0), np.percentile(y, 75, 0)
        ax.plot(np.arange(n), med, color=f"C{i}", label=f"{arm} (median of {len(runs)})")
        ax.fill_between(np.arange(n), lo, hi, color=f"C{i}", alpha=0.2)
    for j, g in enumerate(given):  # a parameter set the search did not start from, on the same score
        ax.axhline(g["score"], color="k", ls=("--", ":", "-.")[j % 3], lw=1, label=f"{g['arm']} (common score)")
    ax.set_xlabel("SA iteration")
    ax.set_ylabel("common score (U under the final weights)")
    ax.set_title("Learning curves: median and IQR over seeds", fontsize=10)
    ax.legend(fontsize=8)
    figures.save_figure(fig, path)


def _speed_figure(path: Path, rows: list[dict], arms: list[str]) -> None:
    plt = figures.pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    for i, arm in enumerate(arms):
        for kind, marker, size in (("chain", ".", 12), ("best", "o", 40)):
            r = [x for x in rows if x["arm"] == arm and x["which"] == kind]
            y = [x["forward_5s"] for x in r]
            jitter = np.random.default_rng(i).uniform(-0.15, 0.15, len(y))
            ax.scatter(i + jitter, y, s=size, marker=marker, color=f"C{i}", alpha=0.5 if kind == "chain" else 0.9,
                       label=None if i else ("every chain's best" if kind == "chain" else "each seed's final best"))
    ax.axhline(CRAWL_DISTANCE, color="k", lw=0.8, ls="--", label=f"crawl threshold ({CRAWL_DISTANCE} m)")
    ax.set_xticks(range(len(arms)), arms)
    ax.set_ylabel(f"forward in the first {CRAWL_SECONDS:g} s [m]")
    ax.legend(fontsize=8)
    figures.save_figure(fig, path)

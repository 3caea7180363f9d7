"""`mjx-infant analyze`: re-simulate a run's trained and untrained robot, compute the gait metrics,
draw the paper's figures into `figures/` and write `gait_metrics.json` and `report.md`."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from mjx_infant.analysis import figures, gait
from mjx_infant.analysis.results import RunResults, load, resimulate
from mjx_infant.model.body import LIMBS, BodyConfig


def gait_metrics(terms: dict, traces: dict, body: BodyConfig) -> dict:
    """`gait.summarize` of the traces, rounded for the report, plus the episode-level measures."""
    g = gait.summarize(traces)
    by_limb = lambda d: {k: round(float(v), 3) for k, v in d.items()}  # noqa: E731
    length = body.head_length + body.torso_length
    return {
        "duty_factor": by_limb(g["duty_factor"]), "stride_period_s": by_limb(g["period_mean"]),
        "stride_period_cv": by_limb(g["period_cv"]),
        "phase_lag_to_left_arm": dict(zip(LIMBS, np.round(g["phase"][0], 3).tolist())),
        "diagonality_percent": round(float(g["diagonality"]), 1), "gait": g["gait"],
        "diagonal_in_phase": bool(g["diagonal_in_phase"]),
        "speed_m_per_s": round(float(g["speed"]), 4),
        "body_lengths_per_s": round(float(gait.body_lengths_per_second(g["speed"], length)), 3),
        "cost_of_transport": round(float(gait.cost_of_transport(terms["power"], body.total_mass, terms["forward"])), 3),
        "roll_return_spread": round(float(g["poincare_spread"]), 4),
        "roll_return_multiplier": round(float(g["poincare_multiplier"]), 3),
        "fell": bool(terms["fell"]), "fall_time_s": terms["fall_time"] if terms["fell"] else None,
    }


# The figures of a report, by file name under the run folder's figures/, with their captions.
FIGURES = {
    "gains_kp.png": ("K_P", lambda run, inf, sims, p: figures.fig_gains(run, "kp", p)),
    "gains_kd.png": ("K_D", lambda run, inf, sims, p: figures.fig_gains(run, "kd", p)),
    "phases.png": ("phases", lambda run, inf, sims, p: figures.fig_phases(run, p)),
    "objective.png": ("objective", lambda run, inf, sims, p: figures.fig_objective(run, p)),
    "roll_phase_portrait.png": ("roll", lambda run, inf, sims, p: figures.fig_roll(sims, p)),
    "gait_diagram.png": ("gait", lambda run, inf, sims, p: figures.fig_gait_diagram(sims, p)),
    "leg_force.png": ("force", lambda run, inf, sims, p: figures.fig_force(sims, p)),
    "snapshots_trained.png": ("trained", lambda run, inf, sims, p: figures.fig_strip(inf, sims, p, "best")),
    "snapshots_untrained.png": ("untrained", lambda run, inf, sims, p: figures.fig_strip(inf, sims, p, "initial")),
}


def analyze(run_dir: str | Path, seconds: float | None = None) -> Path:
    """Writes `figures/*.png`, `gait_metrics.json` and `report.md` into the run folder; returns
    the report's path."""
    run = load(run_dir)
    run.folder.figures.mkdir(exist_ok=True)
    inf, sims = resimulate(run, seconds=seconds)
    for name, (_, draw) in FIGURES.items():
        draw(run, inf, sims, run.folder.figures / name)
    metrics = {name: gait_metrics(sims[name][0], sims[name][1], run.config.body) for name in sims}
    run.folder.gait_metrics_file.write_text(json.dumps(metrics, indent=2) + "\n")
    return _report(run, sims, metrics)


def _report(run: RunResults, sims: dict, metrics: dict) -> Path:
    s = run.summary
    lines = [f"# Run {run.path.name}", "",
             f"{s['iterations_done']} of {s['iterations_total']} iterations"
             f"{'' if s['finished'] else ' (not finished)'}, stages {', '.join(s['stages'])}, "
             f"{run.config.anneal.population} chains ({run.config.anneal.mode}), "
             f"{run.config.episode.seconds:g} s episodes, wall {s['wall_seconds']:.0f} s. Best U {s['best_U']:.4f} "
             "(under the last stage's weights).", "",
             "Trained = `best_params.json`; untrained = the run's initial parameters "
             f"({run.config.anneal.initial or 'the middle of every bound'}). Both re-simulated with the run's config.",
             "", "| metric | trained | untrained |", "|---|---|---|"]
    for key in metrics["best"]:
        lines.append(f"| {key} | {metrics['best'][key]} | {metrics['initial'][key]} |")
    for key in ("forward", "power", "tracking", "eye_height"):
        lines.append(f"| {key} (episode term) | {sims['best'][0][key]:.4g} | {sims['initial'][0][key]:.4g} |")
    rel = run.folder.figures.relative_to(run.path)

    def img(name):
        return f"![{FIGURES[name][0]}]({rel}/{name})"

    lines += ["", "## Training", "", img("gains_kp.png"), "", img("gains_kd.png"), "", img("phases.png"), "",
              img("objective.png"), "", "## Trained against untrained", "", img("roll_phase_portrait.png"), "",
              img("gait_diagram.png"), "", img("leg_force.png"), "", "Trained:", "", img("snapshots_trained.png"),
              "", "Untrained:", "", img("snapshots_untrained.png"), ""]
    run.folder.report_file.write_text("\n".join(lines))
    return run.folder.report_file

"""`mjx-infant analyze`: re-simulate a run's trained and untrained robot (for `analysis.seconds`,
whatever the episode's length), compute the gait metrics, draw the paper's figures into
`figures/` and write `gait_metrics.json` and `report.md`: one table per metric, a row per limb,
and the reason wherever a number could not be computed."""
from __future__ import annotations

import json
import math
from pathlib import Path

from mjx_infant import experiment
from mjx_infant.analysis import figures, gait, motion, steps
from mjx_infant.analysis.results import RunResults, load, resimulate
from mjx_infant.errors import UsageError
from mjx_infant.jobs.runfolder import RunFolder
from mjx_infant.model.body import LIMBS
from mjx_infant.model.infant import Infant


def gait_metrics(terms: dict, traces: dict, infant: Infant, cfg: experiment.Config) -> dict:
    """`gait.summarize` of the traces, knee steps included, plus the episode-level measures
    (body lengths per second, cost of transport, fall), JSON-ready: every NaN is None, with its
    reason under `reasons` (the same key); the phase matrices are nested dicts by limb."""
    knees = steps.Knees(infant.model, cfg.cpg.swing_duration, cfg.body.contact_radius)
    g = gait.summarize(traces, cfg.analysis, fell=bool(terms["fell"]), knees=knees)
    reasons = g.pop("reasons")
    cot = motion.cost_of_transport(terms["power"], infant.mass, terms["forward"])
    return _finite({
        **g, **{k: {a: dict(zip(LIMBS, row)) for a, row in zip(LIMBS, g[k].tolist())}
                for k in ("phase", "phase_coherence")},
        "body_lengths_per_s": motion.body_lengths_per_second(g["speed_m_per_s"],
                                                             cfg.body.head_length + cfg.body.torso_length),
        "cost_of_transport": cot, "fell": bool(terms["fell"]),
        "fall_time_s": terms["fall_time"] if terms["fell"] else None,
        "reasons": {**reasons, "cost_of_transport": None if math.isfinite(cot) else "no forward progress"}})


def _finite(x):
    """NaN and infinities as None (JSON has neither), numpy scalars as Python numbers."""
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    if hasattr(x, "item"):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return round(x, 4) if isinstance(x, float) else x


# The figures of a report, by file name under the run folder's figures/, with their captions; each drawn
# from the run, the body (inf), the re-simulations (sims) and their gait metrics (m) into the path p.
FIGURES = {
    "gains_kp.png": ("K_P", lambda run, inf, sims, m, p: figures.fig_gains(run, "kp", p)),
    "gains_kd.png": ("K_D", lambda run, inf, sims, m, p: figures.fig_gains(run, "kd", p)),
    "phases.png": ("phases", lambda run, inf, sims, m, p: figures.fig_phases(run, p)),
    "objective.png": ("objective", lambda run, inf, sims, m, p: figures.fig_objective(run, p)),
    "roll_phase_portrait.png": ("roll", lambda run, inf, sims, m, p: figures.fig_roll(sims, p, run.config.analysis)),
    "gait_diagram.png": ("gait", lambda run, inf, sims, m, p: figures.fig_gait_diagram(sims, p, run.config.analysis)),
    "hildebrand.png": ("Hildebrand diagram", lambda run, inf, sims, m, p: figures.fig_hildebrand(
        {figures.LABEL[w]: [m[w]] for w in ("best", "initial")}, p, run.config.analysis.phase_tol,
        f"Hildebrand diagram: run {run.path.name}, trained against untrained")),
    "leg_force.png": ("force", lambda run, inf, sims, m, p: figures.fig_force(sims, p)),
    "snapshots_trained.png": ("trained", lambda run, inf, sims, m, p: figures.fig_strip(inf, sims, p, "best")),
    "snapshots_untrained.png": ("untrained", lambda run, inf, sims, m, p: figures.fig_strip(inf, sims, p, "initial")),
}


def analyze(run_dir: str | Path, seconds: float | None = None, out: str | Path | None = None) -> Path:
    """Writes `figures/*.png`, `gait_metrics.json` and `report.md` into the run folder (or the
    folder `out`); returns the report's path. `seconds`: the re-simulation's length (default
    `analysis.seconds`). A folder that cannot be written is a one-line UsageError."""
    run = load(run_dir)
    dest = run.folder if out is None else RunFolder(out)
    inf, sims = resimulate(run, seconds=run.config.analysis.seconds if seconds is None else seconds)
    metrics = {name: gait_metrics(terms, traces, inf, run.config) for name, (terms, traces) in sims.items()}
    try:
        dest.figures.mkdir(parents=True, exist_ok=True)
        for name, (_, draw) in FIGURES.items():
            draw(run, inf, sims, metrics, dest.figures / name)
        dest.gait_metrics_file.write_text(json.dumps(metrics, indent=2) + "\n")
        return _report(run, sims, metrics, dest)
    except OSError as e:
        raise UsageError(f"cannot write the figures, gait_metrics.json and report.md to {dest.path} "
                         f"({e.strerror or e}); pass --out DIR to write them elsewhere") from None


def _cell(value, reason) -> str:
    if isinstance(value, dict):  # a knee measure over the strides
        value = None if value["mean"] is None else f"{value['mean']:.3g} [{value['min']:.3g}, {value['max']:.3g}]"
    if value is None:
        return f"n/a ({reason})" if reason else "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    return f"{value:.3g}" if isinstance(value, float) else str(value)


def _table(title: str, rows: list[tuple[str, str, str]]) -> list[str]:
    return [f"### {title}", "", "| | trained | untrained |", "|---|---|---|",
            *[f"| {name} | {a} | {b} |" for name, a, b in rows], ""]


def _per_limb(path: tuple[str, ...], metrics: dict, limbs=LIMBS) -> list[tuple[str, str, str]]:
    """A row per limb of the by-limb dict at `path` (keys into the metrics, and alike into their
    reasons)."""
    def at(d):
        for k in path:
            d = d.get(k) or {}
        return d

    return [(limb, *(_cell(at(m)[limb], at(m["reasons"]).get(limb)) for m in (metrics["best"], metrics["initial"])))
            for limb in limbs]


def _scalar(key: str, label: str, metrics: dict) -> tuple[str, str, str]:
    b, i = metrics["best"], metrics["initial"]
    return label, _cell(b[key], b["reasons"].get(key)), _cell(i[key], i["reasons"].get(key))


def _why(key: str, label: str, metrics: dict) -> tuple[str, str, str]:
    """Why a verdict is what it is ('irregular', 'no cycle'), or '-' where nothing failed."""
    return label, *(metrics[w]["reasons"].get(key) or "-" for w in ("best", "initial"))


def _development(s: dict) -> list[str]:
    """The stages' table: what each found and what moved (`jobs.stage_bests`)."""
    rows = s.get("stage_bests", [])
    if not rows:
        return []
    head = ["## Development", "",
            "Per stage, as it ended: its best (the race's champion: mean ± SD of its fresh rollouts, under that "
            "stage's weights), whether the stage crowned a new best, how far the best had moved from the start "
            "(largest gain change as a share of its log-span; largest phase change relative to the left arm, in "
            "cycles; twist in rad), and the search over the stage's last fifth: temperature, step sizes (unit "
            "coordinates; a phase's unit is one cycle), acceptance and the share of proposals that fell.", "",
            "| stage | iterations | best U | new best | moved: gains | phases [cyc] | twist [rad] | T | σ gains | "
            "σ phases | acceptance | proposals fell |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]

    def g(r, k):
        v = r.get(k)
        return "–" if v is None else f"{v:.3g}"

    body = [f"| {r['stage']} | {r['iterations'][0]}-{r['iterations'][1]} | {r['best_U_mean']:.3f} ± "
            f"{r['best_U_std']:.3f} (n {r['best_count']:g}) | {'yes' if r['beat_previous'] else 'no'} | "
            f"{r['moved']['gains']:.3f} | {r['moved']['phases']:.3f} | {r['moved']['twist']:.3f} | "
            f"{g(r, 'end_temperature')} | {g(r, 'end_sigma_gains')} | {g(r, 'end_sigma_phases')} | "
            f"{g(r, 'end_acceptance')} | {g(r, 'end_fell_mean')} |" for r in rows]
    return head + body + [""]


KNEE_ROWS = (("knee_strides", "strides"), ("knee_air_per_swing", "flight / nominal swing, mean [min, max]"),
             ("knee_clearance_mm", "clearance [mm], mean [min, max]"),
             ("knee_ahead_mm", "lands ahead of its lift-off [mm], mean [min, max]"),
             ("knee_slip_percent", "slip in support [% of the stride], mean [min, max]"),
             ("knee_flights_per_cycle", "flights per cycle"))


def _report(run: RunResults, sims: dict, metrics: dict, dest: RunFolder) -> Path:
    s, a = run.summary, run.config.analysis
    seconds = len(sims["best"][1]["time"]) * (sims["best"][1]["time"][1] - sims["best"][1]["time"][0])
    lines = [f"# Run {run.path.name}", "",
             f"{s['iterations_done']} of {s['iterations_total']} iterations"
             f"{'' if s['finished'] else ' (not finished)'}, stages {', '.join(s['stages'])}, "
             f"population {run.config.anneal.population} ({run.config.anneal.mode}), "
             f"{run.config.episode.seconds:g} s episodes, wall {s['wall_seconds']:.0f} s. Best U "
             f"{s['best_U_mean']:.4f} ± {s['best_U_std']:.4f} (mean ± SD over its {s['best_count']:g} fresh rollouts, "
             f"under the last stage's weights), found in stage {s['best_stage']}; the lowest single draw was "
             f"{s['draw_best_U']:.4f}.", ""] + _development(s) + [
             "Trained = `best_params.json`; untrained = the run's initial parameters "
             f"({run.config.anneal.initial or 'the middle of every bound'}). Both re-simulated with the run's config "
             f"for {seconds:.3g} s; every gait metric drops the first {a.transient:g} s and uses contacts debounced "
             f"(contacts under {a.min_stance:g} s dropped, gaps under {a.min_swing:g} s filled). "
             "`docs/analysis.md` defines each metric.", "", "## Gait", ""]
    lines += _table("Duty factor (stance share of the stride)", _per_limb(("duty_factor",), metrics))
    lines += _table("Stride period [s]", _per_limb(("stride_period_s",), metrics))
    lines += _table("Stride-period CV", _per_limb(("stride_period_cv",), metrics))
    lines += _table("Touch-down after the left arm's [cycles]", _per_limb(("phase", LIMBS[0]), metrics))
    lines += _table("Gait", [_scalar("gait", "name", metrics),
                             _scalar("hildebrand", "Hildebrand's full name", metrics),
                             _why("gait", "why irregular", metrics),
                             _scalar("diagonality_percent", "diagonality D [%]", metrics),
                             _scalar("hind_duty_percent", "duty factor, legs [%] (the diagram's x)", metrics),
                             _scalar("fore_duty_percent", "duty factor, arms [%]", metrics),
                             _scalar("diagonal_in_phase", "diagonal pairs in phase, left-right anti-phase "
                                     "(the paper's 'diagonal sequence', read as the trot)", metrics)])
    lines += _table("Torso roll (Poincaré section once per pacemaker cycle)", [
        _scalar("limit_cycle", "verdict", metrics), _why("limit_cycle", "why no cycle", metrics),
        _scalar("section_points", "section points", metrics),
        _scalar("roll_amplitude_rad", "roll amplitude, peak to peak [rad]", metrics),
        _scalar("roll_return_spread", "return-map spread / cycle size", metrics),
        _scalar("roll_return_multiplier", "return-map multiplier", metrics)])
    lines += _table("Knee steps (per stride after the transient, on the raw contacts)", [
        (f"{label}, {knee}", trained, untrained) for key, label in KNEE_ROWS
        for knee, trained, untrained in _per_limb((key,), metrics, steps.KNEES)])
    lines += _table("Progress and cost", [
        _scalar("speed_m_per_s", "speed [m/s]", metrics), _scalar("body_lengths_per_s", "body lengths / s", metrics),
        _scalar("cost_of_transport", "cost of transport", metrics), _scalar("fell", "fell", metrics),
        _scalar("fall_time_s", "fall time [s]", metrics),
        *[(f"{k} (episode term)", f"{sims['best'][0][k]:.4g}", f"{sims['initial'][0][k]:.4g}")
          for k in ("forward", "power", "tracking", "eye_height")]])
    rel = dest.figures.relative_to(dest.path)

    def img(name):
        return f"![{FIGURES[name][0]}]({rel}/{name})"

    lines += ["## Training", "", img("gains_kp.png"), "", img("gains_kd.png"), "", img("phases.png"), "",
              img("objective.png"), "", "## Trained against untrained", "", img("roll_phase_portrait.png"), "",
              img("gait_diagram.png"), "", img("hildebrand.png"), "", img("leg_force.png"), "", "Trained:", "", img("snapshots_trained.png"),
              "", "Untrained:", "", img("snapshots_untrained.png"), ""]
    dest.report_file.write_text("\n".join(lines))
    return dest.report_file

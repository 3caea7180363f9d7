"""What a researcher looks at after a run: re-simulations of the trained and untrained robot, gait
metrics, the paper's figures (section 5, Figs. 5-13) and a `report.md` that embeds them.

"Trained" is the run's best parameters (`best_params.json`); "untrained" is the run's initial
parameters (`anneal.initial`, or the middle of every bound). Both are re-simulated with traces on,
from the run's own config, so the figures show exactly what the optimiser's rollouts did.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mjx_infant import body as body_lib, config as config_lib, gait, infant as infant_lib, params as params_lib
from mjx_infant.config import ConfigError


@dataclass
class RunFolder:
    path: Path
    config: infant_lib.Config
    metrics: list[dict]
    summary: dict
    space: params_lib.Space

    def params(self, which: str):
        if which == "best":
            return self.space.load(self.path / "best_params.json")
        if which == "initial":
            return self.space.initial(self.config.anneal.initial)
        raise ConfigError(f"--params must be 'best' or 'initial', got {which!r}")


def load(run_dir: str | Path) -> RunFolder:
    path = Path(run_dir)
    for need in ("config.yaml", "metrics.jsonl", "summary.json", "best_params.json"):
        if not (path / need).is_file():
            raise ConfigError(f"{path} is not a finished-or-checkpointed run folder: {need} is missing")
    cfg = infant_lib.load(path / "config.yaml")
    metrics = read_metrics(path / "metrics.jsonl")
    return RunFolder(path=path, config=cfg, metrics=metrics, summary=json.loads((path / "summary.json").read_text()),
                     space=params_lib.space(cfg.params))


def resimulate(run: RunFolder, which=("initial", "best"), seconds: float | None = None, seed: int = 0):
    """{name: (terms dict, traces dict of numpy arrays)}, one jitted rollout shared by all."""
    import jax

    from mjx_infant import rollout

    cfg = run.config
    if seconds is not None:
        cfg = config_lib.replace(cfg, episode=config_lib.replace(cfg.episode, seconds=seconds))
    inf = infant_lib.build(cfg)
    fn, _ = rollout.make_rollout(inf, run.space, cfg.episode, traces=True)
    fn = jax.jit(fn)
    out = {}
    for name in which:
        res = fn(run.params(name), jax.random.key(seed))
        out[name] = ({k: np.asarray(v).item() for k, v in res.terms._asdict().items()},
                     {k: np.asarray(v) for k, v in res.traces._asdict().items()})
    return inf, out


def gait_metrics(terms: dict, traces: dict, body: body_lib.BodyConfig) -> dict:
    """`gait.summarize` of the traces, rounded for the report, plus the episode-level measures."""
    g = gait.summarize(traces)
    by_limb = lambda d: {k: round(float(v), 3) for k, v in d.items()}  # noqa: E731
    length = body.head_length + body.torso_length
    return {
        "duty_factor": by_limb(g["duty_factor"]), "stride_period_s": by_limb(g["period_mean"]),
        "stride_period_cv": by_limb(g["period_cv"]),
        "phase_lag_to_left_arm": dict(zip(body_lib.LIMBS, np.round(g["phase"][0], 3).tolist())),
        "diagonality_percent": round(float(g["diagonality"]), 1), "gait": g["gait"],
        "diagonal_in_phase": bool(g["diagonal_in_phase"]),
        "speed_m_per_s": round(float(g["speed"]), 4),
        "body_lengths_per_s": round(float(gait.body_lengths_per_second(g["speed"], length)), 3),
        "cost_of_transport": round(float(gait.cost_of_transport(terms["power"], body.total_mass, terms["forward"])), 3),
        "roll_return_spread": round(float(g["poincare_spread"]), 4),
        "roll_return_multiplier": round(float(g["poincare_multiplier"]), 3),
        "fell": bool(terms["fell"]), "fall_time_s": terms["fall_time"] if terms["fell"] else None,
    }


# --- figures ------------------------------------------------------------------------------------

LABEL = {"best": "trained (best)", "initial": "untrained (initial params)"}

def read_metrics(path: Path) -> list[dict]:
    """The rows of a run's metrics.jsonl."""
    return [json.loads(line) for line in Path(path).read_text().splitlines() if line]


def pyplot():
    """matplotlib's pyplot on the headless Agg backend (imported only when a figure is drawn)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    pyplot().close(fig)


def _stage_lines(ax, metrics):
    stages = [m["stage_name"] for m in metrics]
    for i in range(1, len(stages)):
        if stages[i] != stages[i - 1]:
            ax.axvline(metrics[i]["iteration"], color="0.6", ls="--", lw=0.8)
    ymax = ax.get_ylim()[1]
    start = 0
    for i in range(1, len(stages) + 1):
        if i == len(stages) or stages[i] != stages[i - 1]:
            ax.text((metrics[start]["iteration"] + metrics[i - 1]["iteration"]) / 2, ymax, stages[start],
                    ha="center", va="bottom", fontsize=8, color="0.3")
            start = i


def fig_gains(run: RunFolder, which: str, path: Path):
    plt = pyplot()
    it = [m["iteration"] for m in run.metrics]
    names = run.space.groups
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for n in names:
        ax.plot(it, [m["best_params"][which][n] for m in run.metrics], label=n, lw=1.2)
    ax.plot(it, [m["best_params"][which + "b"] for m in run.metrics], label="torso (" + which.upper() + "B)",
            lw=2, color="k")
    ax.set_yscale("log")
    ax.set_xlabel("SA iteration")
    ax.set_ylabel(f"{which.upper()} of the best chain" + (" [N m/rad]" if which == "kp" else " [N m s/rad]"))
    ax.set_title(f"Tuned feedback gains {which.upper()} (paper Fig. {5 if which == 'kp' else 6})")
    _stage_lines(ax, run.metrics)
    ax.legend(fontsize=6, ncol=3, loc="lower right")
    save_figure(fig, path)


def fig_phases(run: RunFolder, path: Path):
    plt = pyplot()
    it = [m["iteration"] for m in run.metrics]
    fig, ax = plt.subplots(figsize=(8, 4))
    for limb in body_lib.LIMBS[1:]:
        lag = [(m["best_params"]["gamma"][limb] - m["best_params"]["gamma"]["left_arm"]) % (2 * np.pi)
               for m in run.metrics]
        ax.plot(it, lag, label=f"{limb} - left_arm")
    ax.plot(it, [(m["best_params"]["gamma_b"] - m["best_params"]["gamma"]["left_arm"]) % (2 * np.pi)
                 for m in run.metrics], label="torso - left_arm", color="k", ls=":")
    ax.set_yticks([0, np.pi / 2, np.pi, 3 * np.pi / 2, 2 * np.pi], ["0", "π/2", "π", "3π/2", "2π"])
    ax.set_xlabel("SA iteration")
    ax.set_ylabel("phase difference [rad]")
    ax.set_title("Phase differences of the oscillators, best chain (paper Fig. 7)")
    _stage_lines(ax, run.metrics)
    ax.legend(fontsize=7)
    save_figure(fig, path)


def fig_objective(run: RunFolder, path: Path):
    plt = pyplot()
    it = [m["iteration"] for m in run.metrics]
    fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
    panels = [("U", ["best_U", "U_mean", "U_min"]), ("forward [m]", ["forward_mean", "best_forward"]),
              ("power [J]", ["power_mean", "best_power"]), ("tracking [rad² s]", ["tracking_mean", "best_tracking"])]
    for ax, (label, keys) in zip(axes.flat, panels):
        for k in keys:
            ax.plot(it, [m[k] for m in run.metrics], label=k)
        ax.set_ylabel(label)
        ax.legend(fontsize=7)
        _stage_lines(ax, run.metrics)
    for ax in axes[1]:
        ax.set_xlabel("SA iteration")
    fig.suptitle("Objective and its terms over the iterations (U under each iteration's weights)")
    save_figure(fig, path)


def fig_roll(sims: dict, path: Path):
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for ax, (name, fig_no) in zip(axes, (("best", 8), ("initial", 9))):
        tr = sims[name][1]
        half = len(tr["time"]) // 4  # drop the first quarter: the transient from the start posture
        ax.plot(tr["roll"][half:], tr["roll_rate"][half:], lw=0.8)
        pts = gait.poincare(tr["time"], tr["roll"], tr["roll_rate"])
        if len(pts):
            ax.plot(pts[:, 0], pts[:, 1], "o", ms=3, color="C3", label="Poincaré section")
            ax.legend(fontsize=7)
        ax.set_xlabel("roll angle [rad]")
        ax.set_ylabel("roll rate [rad/s]")
        ax.set_title(f"{LABEL[name]} (cf. Fig. {fig_no})")
    fig.suptitle("Torso roll in the phase plane (the axes' ranges differ, as in the paper)")
    save_figure(fig, path)


def fig_force(sims: dict, path: Path, limb: str = "left_leg"):
    plt = pyplot()
    k = body_lib.LIMBS.index(limb)
    fig, axes = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
    for ax, (name, fig_no) in zip(axes, (("best", 12), ("initial", 13))):
        tr = sims[name][1]
        ax.plot(tr["time"], tr["limb_force"][:, k], lw=0.8)
        ax.set_ylabel("vertical force [N]")
        ax.set_title(f"{limb}, {LABEL[name]} "
                     f"(cf. Fig. {fig_no})", fontsize=9)
    axes[-1].set_xlabel("time [s]")
    save_figure(fig, path)


def fig_gait_diagram(sims: dict, path: Path):
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(9, 4), sharex=True)
    for ax, name in zip(axes, ("best", "initial")):
        tr = sims[name][1]
        t, c = tr["time"], tr["tip_contact"]
        dt = t[1] - t[0] if len(t) > 1 else 1.0
        for row, limb in enumerate(body_lib.LIMBS):
            on = np.flatnonzero(np.diff(np.concatenate([[0], c[:, row].astype(int), [0]])) == 1)
            off = np.flatnonzero(np.diff(np.concatenate([[0], c[:, row].astype(int), [0]])) == -1)
            ax.broken_barh([(t[a], (b - a) * dt) for a, b in zip(on, off)], (row - 0.4, 0.8), color=f"C{row}")
        ax.set_yticks(range(4), body_lib.LIMBS, fontsize=8)
        ax.set_title(LABEL[name], fontsize=9)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("Hildebrand gait diagram: stance (tip on the floor) per limb")
    save_figure(fig, path)


def fig_strip(inf, sims: dict, path: Path, name: str):
    from PIL import Image

    from mjx_infant import render

    tr = sims[name][1]
    img = render.strip(inf.model, tr["qpos"], tr["time"], count=6)
    Image.fromarray(img).save(path)


def analyze(run_dir: str | Path, seconds: float | None = None) -> Path:
    """Writes `figures/*.png` and `report.md` into the run folder; returns the report's path."""
    run = load(run_dir)
    out = run.path / "figures"
    out.mkdir(exist_ok=True)
    inf, sims = resimulate(run, seconds=seconds)
    made = {
        "gains_kp.png": lambda p: fig_gains(run, "kp", p), "gains_kd.png": lambda p: fig_gains(run, "kd", p),
        "phases.png": lambda p: fig_phases(run, p), "objective.png": lambda p: fig_objective(run, p),
        "roll_phase_portrait.png": lambda p: fig_roll(sims, p), "leg_force.png": lambda p: fig_force(sims, p),
        "gait_diagram.png": lambda p: fig_gait_diagram(sims, p),
        "snapshots_trained.png": lambda p: fig_strip(inf, sims, p, "best"),
        "snapshots_untrained.png": lambda p: fig_strip(inf, sims, p, "initial"),
    }
    for name, draw in made.items():
        draw(out / name)
    metrics = {name: gait_metrics(sims[name][0], sims[name][1], run.config.body) for name in sims}
    (run.path / "gait_metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    return _report(run, sims, metrics)


def _report(run: RunFolder, sims: dict, metrics: dict) -> Path:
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
    lines += ["", "## Training", "", "![K_P](figures/gains_kp.png)", "", "![K_D](figures/gains_kd.png)", "",
              "![phases](figures/phases.png)", "", "![objective](figures/objective.png)", "",
              "## Trained against untrained", "", "![roll](figures/roll_phase_portrait.png)", "",
              "![gait](figures/gait_diagram.png)", "", "![force](figures/leg_force.png)", "",
              "Trained:", "", "![trained](figures/snapshots_trained.png)", "", "Untrained:", "",
              "![untrained](figures/snapshots_untrained.png)", ""]
    path = run.path / "report.md"
    path.write_text("\n".join(lines))
    return path

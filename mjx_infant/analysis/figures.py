"""The paper's figures (section 5, Figs. 5-13) from a run's metrics and its re-simulations, and
Hildebrand's diagram of any gait metrics, drawn headless (matplotlib's Agg backend, imported only
when a figure is drawn)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from mjx_infant.analysis import contacts, hildebrand, roll
from mjx_infant.analysis.results import RunResults
from mjx_infant.experiment import AnalysisConfig
from mjx_infant.model.body import LIMBS

LABEL = {"best": "trained (best)", "initial": "untrained (initial params)"}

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


def fig_gains(run: RunResults, which: str, path: Path):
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


def fig_phases(run: RunResults, path: Path):
    plt = pyplot()
    it = [m["iteration"] for m in run.metrics]
    fig, ax = plt.subplots(figsize=(8, 4))
    for limb in LIMBS[1:]:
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


def fig_objective(run: RunResults, path: Path):
    plt = pyplot()
    it = [m["iteration"] for m in run.metrics]
    fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
    panels = [("U", ["best_U_mean", "draw_best_U", "U_mean", "U_min"]), ("forward [m]", ["forward_mean", "best_forward"]),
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


def fig_roll(sims: dict, path: Path, cfg: AnalysisConfig = AnalysisConfig()):
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for ax, (name, fig_no) in zip(axes, (("best", 8), ("initial", 9))):
        tr = sims[name][1]
        keep = tr["time"] >= tr["time"][0] + cfg.transient  # the start transient, as in the metrics
        ax.plot(tr["roll"][keep], tr["roll_rate"][keep], lw=0.8)
        pts = roll.poincare(tr["time"], tr["roll"], tr["roll_rate"], tr["phase_pace"], cfg.section_phase,
                            cfg.transient)
        if len(pts):
            ax.plot(pts[:, 0], pts[:, 1], "o", ms=3, color="C3", label="Poincaré section (once per cycle)")
            ax.legend(fontsize=7)
        ax.set_xlabel("roll angle [rad]")
        ax.set_ylabel("roll rate [rad/s]")
        ax.set_title(f"{LABEL[name]} (cf. Fig. {fig_no})")
    fig.suptitle("Torso roll in the phase plane (the axes' ranges differ, as in the paper)")
    save_figure(fig, path)


def fig_force(sims: dict, path: Path, limb: str = "left_leg"):
    plt = pyplot()
    k = LIMBS.index(limb)
    fig, axes = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
    for ax, (name, fig_no) in zip(axes, (("best", 12), ("initial", 13))):
        tr = sims[name][1]
        ax.plot(tr["time"], tr["limb_force"][:, k], lw=0.8)
        ax.set_ylabel("vertical force [N]")
        ax.set_title(f"{limb}, {LABEL[name]} "
                     f"(cf. Fig. {fig_no})", fontsize=9)
    axes[-1].set_xlabel("time [s]")
    save_figure(fig, path)


def fig_gait_diagram(sims: dict, path: Path, cfg: AnalysisConfig = AnalysisConfig()):
    """Stance bars of the debounced contacts the metrics use; the dropped transient is greyed."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(9, 4), sharex=True)
    for ax, name in zip(axes, ("best", "initial")):
        tr = sims[name][1]
        t = tr["time"]
        c = contacts.debounce(t, tr["tip_contact"], cfg.min_stance, cfg.min_swing).astype(int)
        dt = t[1] - t[0] if len(t) > 1 else 1.0
        for row, limb in enumerate(LIMBS):
            edges = np.diff(np.concatenate([[0], c[:, row], [0]]))
            on, off = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
            ax.broken_barh([(t[a], (b - a) * dt) for a, b in zip(on, off)], (row - 0.4, 0.8), color=f"C{row}")
        if len(t):
            ax.axvspan(t[0] - dt, t[0] + cfg.transient, color="0.85", zorder=0, label="transient (not analysed)")
            ax.legend(fontsize=7, loc="upper right")
        ax.set_yticks(range(4), LIMBS, fontsize=8)
        ax.set_title(LABEL[name], fontsize=9)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("Footfall diagram: stance (tip on the floor, debounced) per limb")
    save_figure(fig, path)


def fig_strip(inf, sims: dict, path: Path, name: str):
    from PIL import Image

    from mjx_infant.analysis import render

    tr = sims[name][1]
    img = render.strip(inf.model, tr["qpos"], tr["time"], count=6)
    Image.fromarray(img).save(path)


BAND_COLOURS = {"pace": "#dcdcdc", "lateral couplets": "#fbe3cc", "singlefoot": "#fff4bf",
                "diagonal couplets": "#dcefd6", "trot": "#b9ddb0"}
SHORT_SEQUENCE = {"lateral-sequence": "LS", "diagonal-sequence": "DS"}
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">")


def hildebrand_axes(ax, tol: float, xlim=(20.0, 100.0)) -> list:
    """Hildebrand's diagram on ``ax`` (hindlimb duty factor [%] on x, D [%] on y): the named bands of
    D (`hildebrand.bands` at ``tol``), the walk/run boundary at duty 50 %, Cartmill et al.'s
    support-optimal lines (S_hind = S_fore = the plotted duty) and Righetti et al.'s region; returns
    the legend handles of the lines and the region."""
    import textwrap

    from matplotlib.patches import Rectangle

    for band, lo, hi in hildebrand.bands(tol):
        sequence, _, couplets = band.partition(" ")
        key, label = (couplets, f"{SHORT_SEQUENCE[sequence]} {couplets}") if couplets else (band, band)
        ax.axhspan(lo, hi, color=BAND_COLOURS[key], lw=0, zorder=0)
        ax.text(xlim[0] + 1, (lo + hi) / 2, label, ha="left", va="center", fontsize=7, color="0.25", zorder=1)
    ax.axvline(50, color="0.45", ls=":", lw=0.9, zorder=1)
    ax.text(50.5, 99, "walks →", ha="left", va="top", fontsize=7, color="0.35")
    ax.text(49.5, 99, "← runs", ha="right", va="top", fontsize=7, color="0.35")
    s = np.linspace(*xlim, 500)
    handles = [ax.plot(s, d, color="k", ls=ls, lw=1.3, zorder=2, label=f"support-optimal, {label}")[0]
               for (label, d), ls in zip(hildebrand.support_optimal(s).items(), ("-", "--", "-."))]
    source, what = hildebrand.INFANTS[0]
    handles.append(ax.add_patch(Rectangle((50, 0), 50, 50, fill=False, hatch="///", ec="C0", lw=0, alpha=0.35,
                                          zorder=1, label=textwrap.fill(f"{source}: {what} (a region, no values)", 50))))
    ax.set_xlim(*xlim)
    ax.set_ylim(0, 100)
    ax.set_yticks(range(0, 101, 25))
    ax.set_xlabel("hindlimb duty factor [% of the stride]")
    ax.set_ylabel("diagonality D [% of the stride]")
    return handles


def hildebrand_legend(lax, handles: list) -> None:
    """The diagram's legend and footnote on the (empty) axes ``lax``: its sources, and that no infant
    source gives values to plot."""
    import textwrap

    lax.axis("off")
    leg = lax.legend(handles=handles, fontsize=7.5, loc="upper left", frameon=False, borderaxespad=0)
    note = ("Bands: Hildebrand's names (docs/analysis.md). Support-optimal lines: Cartmill, Lemelin & Schmitt "
            "2002, each where it lies in its own band, at S_hind = S_fore = the plotted duty. Infants: no source "
            "gives (duty, D) values this project could verify, so none is plotted as a point. "
            + " ".join(f"{source}: {what}." for source, what in hildebrand.INFANTS[1:]))
    lax.text(0, 0, textwrap.fill(note, 62), transform=lax.transAxes, ha="left", va="bottom", fontsize=7,
             color="0.2")
    lax.add_artist(leg)


def duty_range(values) -> tuple[float, float]:
    """The diagram's x range: 20-100 %, widened to every finite duty in ``values``."""
    v = [x for x in values if x is not None and np.isfinite(x)]
    return (min(20.0, 10 * np.floor(min(v, default=20.0) / 10)), 100.0)


def fig_hildebrand(groups: dict, path: Path, tol: float, title: str):
    """Hildebrand's diagram of gait metrics: ``groups`` maps a label to a list of metric dicts
    (`gait.summarize`'s or `evaluation.measure`'s: ``hind_duty_percent``, ``diagonality_percent``,
    ``hildebrand``); a group's points share a marker and colour, hollow where the gait is irregular
    (its D then only the mean lags'). Points without a duty or a D are counted, not drawn."""
    plt = pyplot()
    fig, (ax, lax) = plt.subplots(1, 2, figsize=(11, 6), gridspec_kw={"width_ratios": [2.4, 1]})
    xlim = duty_range([p["hind_duty_percent"] for ps in groups.values() for p in ps])
    handles = hildebrand_axes(ax, tol, xlim)
    for k, (label, ps) in enumerate(groups.items()):
        shown = [p for p in ps if p["hind_duty_percent"] is not None and p["diagonality_percent"] is not None
                 and np.isfinite(p["hind_duty_percent"]) and np.isfinite(p["diagonality_percent"])]
        colour, marker = f"C{k + 1}", MARKERS[k % len(MARKERS)]
        x = np.array([p["hind_duty_percent"] for p in shown])
        y = np.array([p["diagonality_percent"] for p in shown])
        regular = np.array([p["hildebrand"] != "irregular" for p in shown], bool)
        ax.scatter(x[regular], y[regular], s=55, marker=marker, color=colour, ec="k", lw=0.6, zorder=4)
        ax.scatter(x[~regular], y[~regular], s=55, marker=marker, facecolor="none", ec=colour, lw=1.5, zorder=4)
        handles.append(ax.scatter([], [], s=55, marker=marker, color=colour, ec="k", lw=0.6,
                                  label=f"{label} ({len(shown)} of {len(ps)} with a duty and a D)"))
    handles.append(ax.scatter([], [], s=55, marker="o", facecolor="none", ec="0.3", lw=1.5,
                              label="hollow: irregular contacts (D of the mean lags)"))
    hildebrand_legend(lax, handles)
    ax.set_title(title, fontsize=10)
    save_figure(fig, path)

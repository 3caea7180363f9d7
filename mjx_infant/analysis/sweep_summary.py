"""A sweep at a glance: `summary.csv` (a row per point: labels, progress, best U and its terms, the
last iteration's statistics) and `comparison.png` (best U over the iterations per point, and each
condition's best forward displacement with the seeds as dots), from the points' run folders."""
from __future__ import annotations

import csv
from pathlib import Path

from mjx_infant.analysis import figures
from mjx_infant.jobs.runfolder import SweepFolder

SEED_KEY = "anneal.seed"  # the replicate axis of the comparison figure


def _rows(folder: SweepFolder) -> tuple[list[str], list[dict], list[list[dict]]]:
    """The axes, one summary row per point, and each point's metrics (read once, for the figure too)."""
    index = folder.index()["points"]
    axes = list(index[0]["labels"])
    rows, metrics = [], []
    for p in index:
        run = folder.run_folder(p)
        row = {"point": p["name"], "group": p["group"] + 1, **p["labels"]}
        summary = run.summary()
        row.update(iterations_done=summary.get("iterations_done", 0), iterations_total=summary.get("iterations_total"),
                   finished=summary.get("finished", False), wall_seconds=summary.get("wall_seconds"),
                   best_U=summary.get("best_U_mean"))
        for k, v in summary.get("best_terms", {}).items():
            row[f"best_{k}"] = v
        m = run.metrics()
        for k in ("stage_name", "temperature", "acceptance", "U_mean"):
            row[f"last_{k}"] = m[-1][k] if m else None
        row["run_dir"] = p["run_dir"]
        rows.append(row)
        metrics.append(m)
    return axes, rows, metrics


def write(sweep_dir: str | Path) -> Path:
    """Writes summary.csv and comparison.png from the points' run folders (any progress)."""
    folder = SweepFolder(sweep_dir)
    axes, rows, metrics = _rows(folder)
    fields = list(dict.fromkeys(k for r in rows for k in r))
    with open(folder.summary_file, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    _figure(folder.comparison_figure, axes, rows, metrics)
    return folder.summary_file


def _figure(path: Path, axes: list[str], rows: list[dict], metrics: list[list[dict]]) -> None:
    plt = figures.pyplot()
    conditions = [a for a in axes if a != SEED_KEY]

    def condition(r):
        return ", ".join(f"{a.split('.')[-1]}={r[a]}" for a in conditions) or "all"

    names = list(dict.fromkeys(condition(r) for r in rows))
    colours = {c: plt.cm.tab10(i % 10) for i, c in enumerate(names)}
    fig, (ax_u, ax_f) = plt.subplots(1, 2, figsize=(12, 4.5), gridspec_kw={"width_ratios": [3, 2]})
    for r, m in zip(rows, metrics):
        ax_u.plot([x["iteration"] for x in m], [x["best_U_mean"] for x in m], color=colours[condition(r)], lw=1, alpha=0.8)
    for c in names:
        ax_u.plot([], [], color=colours[c], label=c)
    ax_u.set_xlabel("SA iteration")
    ax_u.set_ylabel("best U, under the current stage's weights")
    ax_u.set_title("one line per point (best U is re-costed when the weights change)", fontsize=9)
    ax_u.legend(fontsize=8)
    for i, c in enumerate(names):
        pts = [r for r in rows if condition(r) == c and r.get("best_forward") is not None]
        fwd = [r["best_forward"] for r in pts]
        for r, x in zip(pts, fwd):
            ax_f.scatter(i, x, color=colours[c], marker="x" if r.get("best_fell") else "o", zorder=3)
        if fwd:
            ax_f.hlines(sum(fwd) / len(fwd), i - 0.3, i + 0.3, color="k", lw=2)
    ax_f.set_xticks(range(len(names)), names, rotation=20, ha="right", fontsize=8)
    ax_f.set_ylabel("best point's forward displacement [m]")
    ax_f.set_title("each point (x: its best fell); bar: mean", fontsize=9)
    ax_f.axhline(0, color="0.7", lw=0.8)
    figures.save_figure(fig, path)

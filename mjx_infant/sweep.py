"""Sweeps: a base config and axes of overrides; every point is a normal run folder.

A sweep file (YAML):

    base: ../quick.yaml              # the base config, relative to this file
    set: {anneal.population: 8}      # optional overrides for every point
    combine: product                 # product (a grid, the default) or zip (a list of points)
    axes:
      anneal.seed: [0, 1, 2]         # a config key and its values (the label is the value)
      order:                         # a named axis: label -> overrides
        paper: {}
        reversed: {schedule.order: [bipedal, efficient, primitive, tones]}

Points whose configs differ only in `develop.NUMERIC` keys (seeds, annealer settings, objective
scales and weights, the whole stage schedule at equal total length, gait, reflex and tones
numbers, the start point) form one group and run as one program: `vmap` over points x chains,
one compile. Points that differ anywhere else (population, episode length, body, floor, chunk,
annealer mode...) form separate groups, run one after another. `mjx-infant sweep --plan` prints
the groups without running anything.

The sweep folder:

    sweep.yaml          the sweep file as given (with `base` made absolute)
    sweep.json          the expanded points: name, labels, overrides, group, run folder
    points/NAME/        one run folder per point (resume, analyze and render work on it)
    summary.csv         one row per point: labels, progress, best U and its terms, last iteration's stats
    comparison.png      best U over the iterations, and each condition's best forward displacement

`mjx-infant resume SWEEP_DIR` continues a stopped sweep: finished groups are skipped, the group in
flight resumes from its points' newest common checkpoint.
"""
from __future__ import annotations

import csv
import itertools
import json
import re
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from mjx_infant import analysis, config as config_lib, develop, infant as infant_lib, job, shard
from mjx_infant.config import ConfigError

SEED_KEY = "anneal.seed"  # the replicate axis of the comparison figure


@dataclass(frozen=True)
class Point:
    name: str
    labels: dict  # axis -> label
    overrides: tuple[str, ...]  # key=value, JSON-valued


def _label(value) -> str:
    text = "-".join(map(str, value)) if isinstance(value, (list, tuple)) else str(value)
    return re.sub(r"[^A-Za-z0-9.+-]", "", text) or "x"


def _overrides(mapping: dict, where: str) -> list[str]:
    if not isinstance(mapping, dict):
        raise ConfigError(f"{where}: expected a mapping of config keys to values, got {mapping!r}")
    return [f"{k}={json.dumps(v)}" for k, v in mapping.items()]


def read(path: str | Path) -> tuple[Path, list[str], list[Point], dict]:
    """(base config path, overrides for every point, the points, the raw spec) of a sweep file."""
    path = Path(path)
    spec = config_lib.read_file(path, "sweep file", "YAML")
    if not isinstance(spec, dict):
        raise ConfigError(f"{path}: a sweep file is a mapping with keys base, set, combine, axes")
    unknown = sorted(set(spec) - {"base", "set", "combine", "axes"})
    if unknown:
        raise ConfigError(f"'{unknown[0]}' in {path}: unknown key; valid keys: axes, base, combine, set")
    if "base" not in spec:
        raise ConfigError(f"{path}: 'base' (the base config) is missing")
    base = (path.parent / spec["base"]).resolve()
    if not base.is_file():
        raise ConfigError(f"'base' in {path}: {base} does not exist")
    common = _overrides(spec.get("set") or {}, f"'set' in {path}")
    axes = spec.get("axes") or {}
    if not isinstance(axes, dict) or not axes:
        raise ConfigError(f"'axes' in {path}: at least one axis is needed (key: [values] or name: {{label: overrides}})")
    options = []
    for axis, values in axes.items():
        where = f"'axes.{axis}' in {path}"
        if isinstance(values, list) and values:
            options.append([(_label(v), [f"{axis}={json.dumps(v)}"]) for v in values])
        elif isinstance(values, dict) and values:
            options.append([(_label(lab), _overrides(ov or {}, f"{where}, label {lab!r}")) for lab, ov in values.items()])
        else:
            raise ConfigError(f"{where}: expected a non-empty list of values or a mapping label -> overrides")
    combine = spec.get("combine", "product")
    if combine == "product":
        combos = list(itertools.product(*options))
    elif combine == "zip":
        if len({len(o) for o in options}) != 1:
            raise ConfigError(f"'combine' in {path}: zip needs axes of equal length, got {[len(o) for o in options]}")
        combos = list(zip(*options))
    else:
        raise ConfigError(f"'combine' in {path}: {combine!r} is not one of ['product', 'zip']")
    names = list(axes)
    points = []
    for combo in combos:
        labels = {a: lab for a, (lab, _) in zip(names, combo)}
        name = "_".join(f"{a.split('.')[-1]}-{lab}" for a, lab in labels.items())
        points.append(Point(name=name, labels=labels, overrides=tuple(o for _, ovs in combo for o in ovs)))
    if len({p.name for p in points}) != len(points):
        raise ConfigError(f"'axes' in {path}: two points get the same name; make the labels distinct")
    return base, common, points, spec


def configs(base: Path, common: list[str], points: list[Point], extra: list[str] = ()) -> list:
    """Each point's checked config; an error names the point and the key."""
    out = []
    for p in points:
        try:
            cfg = infant_lib.load(base, [*common, *p.overrides, *extra])
            out.append(job.resolve(cfg, f"{base} (point {p.name})"))
        except ConfigError as e:
            raise ConfigError(f"sweep point {p.name}: {e}") from None
    return out


def groups(cfgs: list) -> list[list[int]]:
    """Point indices grouped by `develop.static_signature`, in order of first appearance."""
    by_sig: dict[str, list[int]] = {}
    for i, c in enumerate(cfgs):
        by_sig.setdefault(develop.static_signature(c), []).append(i)
    return list(by_sig.values())


def plan_text(points: list[Point], cfgs: list) -> str:
    lines = []
    for g, idx in enumerate(groups(cfgs)):
        c = cfgs[idx[0]]
        lines.append(f"group {g + 1}: one program, {len(idx)} points x {c.anneal.population} chains, "
                     f"{c.episode.seconds:g} s episodes")
        lines += [f"  {points[i].name}" for i in idx]
    return "\n".join(lines)


def start(sweep_path, sweep_dir: str | None, overwrite: bool, extra: list[str] = (),
          max_iterations: int | None = None, plan_only: bool = False) -> int:
    base, common, points, spec = read(sweep_path)
    cfgs = configs(base, common, points, list(extra))
    if plan_only:
        print(plan_text(points, cfgs))
        return 0
    stamp = shard.broadcast_text(time.strftime("%Y%m%d-%H%M%S"))
    sweep_dir = Path(sweep_dir) if sweep_dir else Path("runs") / f"sweep-{Path(sweep_path).stem}-{stamp}"
    job.check_new(sweep_dir, overwrite, "sweep")
    if shard.is_primary():
        sweep_dir.mkdir(parents=True, exist_ok=True)
        shutil.rmtree(sweep_dir / "points", ignore_errors=True)
        for p, c in zip(points, cfgs):
            job.prepare(sweep_dir / "points" / p.name, c)
        (sweep_dir / "sweep.yaml").write_text(yaml.safe_dump(dict(spec, base=str(base)), sort_keys=False))
        index = {"extra_overrides": list(extra), "points": [
            {"name": p.name, "labels": p.labels, "overrides": list(p.overrides), "group": g,
             "run_dir": f"points/{p.name}"} for g, idx in enumerate(groups(cfgs)) for p in (points[i] for i in idx)]}
        (sweep_dir / "sweep.json").write_text(json.dumps(index, indent=2) + "\n")
        print(plan_text(points, cfgs))
    shard.barrier("sweep prepared")
    return _run(sweep_dir, fresh=True, max_iterations=max_iterations)


def is_sweep(path) -> bool:
    return (Path(path) / "sweep.json").is_file()


def resume(sweep_dir, max_iterations: int | None = None) -> int:
    return _run(Path(sweep_dir), fresh=False, max_iterations=max_iterations)


def _finished(run_dir: Path) -> bool:
    path = run_dir / "summary.json"
    return path.is_file() and json.loads(path.read_text()).get("finished", False)


def _run(sweep_dir: Path, fresh: bool, max_iterations: int | None) -> int:
    index = json.loads((sweep_dir / "sweep.json").read_text())["points"]
    n_groups = 1 + max(p["group"] for p in index)
    code = 0
    for g in range(n_groups):
        dirs = [sweep_dir / p["run_dir"] for p in index if p["group"] == g]
        if all(_finished(d) for d in dirs):
            continue
        code = job.run_group(dirs, fresh=fresh, max_iterations=max_iterations,
                             desc=f"group {g + 1}/{n_groups} ({len(dirs)} points)")
        if shard.is_primary():
            summarise(sweep_dir)
        shard.barrier(f"group {g} summarised")
        if code or not all(_finished(d) for d in dirs):
            print(f"sweep stopped in group {g + 1} of {n_groups}; continue with `mjx-infant resume {sweep_dir}`")
            return code
    if shard.is_primary():
        summarise(sweep_dir)
        print(f"sweep done: {len(index)} points in {n_groups} group(s); summary in {sweep_dir / 'summary.csv'}")
    return code


def _rows(sweep_dir: Path) -> tuple[list[str], list[dict], list[list[dict]]]:
    """The axes, one summary row per point, and each point's metrics (read once, for the figure too)."""
    index = json.loads((sweep_dir / "sweep.json").read_text())["points"]
    axes = list(index[0]["labels"])
    rows, metrics = [], []
    for p in index:
        d = sweep_dir / p["run_dir"]
        row = {"point": p["name"], "group": p["group"] + 1, **p["labels"]}
        summary = json.loads((d / "summary.json").read_text()) if (d / "summary.json").is_file() else {}
        row.update(iterations_done=summary.get("iterations_done", 0), iterations_total=summary.get("iterations_total"),
                   finished=summary.get("finished", False), wall_seconds=summary.get("wall_seconds"),
                   best_U=summary.get("best_U"))
        for k, v in summary.get("best_terms", {}).items():
            row[f"best_{k}"] = v
        m = analysis.read_metrics(d / "metrics.jsonl") if (d / "metrics.jsonl").is_file() else []
        for k in ("stage_name", "temperature", "acceptance", "U_mean"):
            row[f"last_{k}"] = m[-1][k] if m else None
        row["run_dir"] = p["run_dir"]
        rows.append(row)
        metrics.append(m)
    return axes, rows, metrics


def summarise(sweep_dir: Path) -> Path:
    """Writes summary.csv and comparison.png from the points' run folders (any progress)."""
    axes, rows, metrics = _rows(sweep_dir)
    fields = list(dict.fromkeys(k for r in rows for k in r))
    with open(sweep_dir / "summary.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    _figure(sweep_dir, axes, rows, metrics)
    return sweep_dir / "summary.csv"


def _figure(sweep_dir: Path, axes: list[str], rows: list[dict], metrics: list[list[dict]]) -> None:
    plt = analysis.pyplot()
    conditions = [a for a in axes if a != SEED_KEY]

    def condition(r):
        return ", ".join(f"{a.split('.')[-1]}={r[a]}" for a in conditions) or "all"

    names = list(dict.fromkeys(condition(r) for r in rows))
    colours = {c: plt.cm.tab10(i % 10) for i, c in enumerate(names)}
    fig, (ax_u, ax_f) = plt.subplots(1, 2, figsize=(12, 4.5), gridspec_kw={"width_ratios": [3, 2]})
    for r, m in zip(rows, metrics):
        ax_u.plot([x["iteration"] for x in m], [x["best_U"] for x in m], color=colours[condition(r)], lw=1, alpha=0.8)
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
    analysis.save_figure(fig, sweep_dir / "comparison.png")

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

`base` may also name another sweep file: this one then extends it, as a variant of a study that
changes a few keys. Its `set` is laid over the other's (a key in both takes this file's value), and
its `axes` and `combine`, where given, replace the other's; the other's `base` is the run config.

Points whose configs differ only in `experiment.NUMERIC` keys (seeds, annealer settings, objective
scales and weights, the whole stage schedule at equal total length, gait, reflex and tones
numbers, the start point) form one group and run as one program: `vmap` over points x chains,
one compile. Points that differ anywhere else (population, episode length, body, floor, chunk,
annealer mode...) form separate groups, run one after another. `mjx-infant sweep --plan` prints
the groups without running anything.

The sweep folder:

    sweep.yaml          the sweep file with `base` made absolute (the run config; a sweep it
                        extends is folded in)
    sweep.json          the expanded points: name, labels, overrides, group, run folder
    points/NAME/        one run folder per point (resume, analyze and render work on it)
    summary.csv         one row per point: labels, progress, best U and its terms, last iteration's stats
    comparison.png      best U over the iterations, and each condition's best forward displacement

The last two are written after each group by the `after_group` hook (the CLI passes
`analysis.sweep_summary.write`). `mjx-infant resume SWEEP_DIR` continues a stopped sweep:
finished points are skipped, the group in flight resumes from its points' newest common checkpoint
(or point by point, when they share none). The sweep job holds every point folder's lock.
"""
from __future__ import annotations

import itertools
import json
import re
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import yaml

from mjx_infant import config, experiment
from mjx_infant.errors import ConfigError, UsageError
from mjx_infant.jobs import develop, lock, processes
from mjx_infant.jobs.runfolder import SweepFolder, check_new


@dataclass(frozen=True)
class SweepPoint:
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


def _spec(path: Path, seen: tuple[Path, ...] = ()) -> dict:
    """The sweep file's keys with `base` the absolute run config and the sweeps it extends folded in."""
    spec = config.read_file(path, "sweep file", "YAML")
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
    parent = config.read_file(base, "base", "YAML")
    if not (isinstance(parent, dict) and "base" in parent):  # a run config: its keys are sections, never `base`
        return dict(spec, base=base)  # `read` checks its `set` (`_overrides`)
    own = spec.get("set") or {}
    if not isinstance(own, dict):  # checked here only where it is merged
        raise ConfigError(f"'set' in {path}: expected a mapping of config keys to values, got {own!r}")
    if base in (*seen, path.resolve()):
        raise ConfigError(f"'base' in {path}: {base} leads back to this file; sweep files cannot extend each other "
                          "in a cycle")
    out = _spec(base, (*seen, path.resolve()))
    return {"base": out["base"], "set": {**(out.get("set") or {}), **own},
            **{k: spec.get(k, out.get(k)) for k in ("combine", "axes") if k in spec or k in out}}


def read(path: str | Path) -> tuple[Path, list[str], list[SweepPoint], dict]:
    """(base config path, overrides for every point, the points, the spec with `base` the absolute
    run config and any sweep it extends folded in) of a sweep file."""
    path = Path(path)
    spec = _spec(path)
    base = spec["base"]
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
        points.append(SweepPoint(name=name, labels=labels, overrides=tuple(o for _, ovs in combo for o in ovs)))
    if len({p.name for p in points}) != len(points):
        raise ConfigError(f"'axes' in {path}: two points get the same name; make the labels distinct")
    return base, common, points, spec


def configs(base: Path, common: list[str], points: list[SweepPoint], extra: list[str] = ()) -> list:
    """Each point's checked config; an error names the point and the key."""
    out = []
    for p in points:
        try:
            cfg = experiment.load(base, [*common, *p.overrides, *extra])
            out.append(develop.resolve(cfg, f"{base} (point {p.name})"))
        except ConfigError as e:
            raise ConfigError(f"sweep point {p.name}: {e}") from None
    return out


def groups(cfgs: list) -> list[list[int]]:
    """Point indices grouped by `experiment.static_signature`, in order of first appearance."""
    by_sig: dict[str, list[int]] = {}
    for i, c in enumerate(cfgs):
        by_sig.setdefault(experiment.static_signature(c), []).append(i)
    return list(by_sig.values())


def plan_text(points: list[SweepPoint], cfgs: list) -> str:
    lines = []
    for g, idx in enumerate(groups(cfgs)):
        c = cfgs[idx[0]]
        lines.append(f"group {g + 1}: one program, {len(idx)} points x {c.anneal.population} chains, "
                     f"{c.episode.seconds:g} s episodes")
        lines += [f"  {points[i].name}" for i in idx]
    return "\n".join(lines)


def start(sweep_path, sweep_dir: str | None, overwrite: bool, extra: list[str] = (),
          max_iterations: int | None = None, plan_only: bool = False,
          after_group: Callable[[Path], object] | None = None, resume_with: str | None = None) -> int:
    """Runs a sweep file's points group by group; `after_group(sweep_dir)` runs on the primary
    process after each group (the CLI writes the summary table and figure there). `resume_with`:
    the command that continues the sweep, said when it stops (default: `mjx-infant resume` of the
    sweep folder)."""
    base, common, points, spec = read(sweep_path)
    cfgs = configs(base, common, points, list(extra))
    if plan_only:
        print(plan_text(points, cfgs))
        return 0
    stamp = processes.broadcast_text(time.strftime("%Y%m%d-%H%M%S"))
    folder = SweepFolder(Path(sweep_dir) if sweep_dir else Path("runs") / f"sweep-{Path(sweep_path).stem}-{stamp}")
    with lock.held([(folder.lock_file, folder.path)]):
        check_new(folder.path, overwrite, "sweep")
        if processes.is_primary():
            try:
                _prepare(folder, base, points, cfgs, spec, list(extra))
            except OSError as e:
                raise UsageError(f"cannot write to {folder.path}: {e.strerror or e}") from None
            print(plan_text(points, cfgs))
        processes.barrier("sweep prepared")
        with lock.held(_point_locks(folder, [p.name for p in points])):  # after _prepare, which clears points/
            return _run(folder, fresh=True, max_iterations=max_iterations, after_group=after_group,
                        resume_with=resume_with)


def _point_locks(folder: SweepFolder, names: list[str]) -> list:
    """Every point folder's lock: held for the whole sweep job, so that no point is resumed on its
    own while the sweep may reach its group."""
    return [(folder.point(n).lock_file, folder.point(n).path) for n in names]


def _prepare(folder: SweepFolder, base: Path, points: list[SweepPoint], cfgs: list, spec: dict, extra: list) -> None:
    shutil.rmtree(folder.points, ignore_errors=True)
    for p, c in zip(points, cfgs):
        folder.point(p.name).prepare(c)
    folder.spec_file.write_text(yaml.safe_dump(dict(spec, base=str(base)), sort_keys=False))
    index = {"extra_overrides": extra, "points": [
        {"name": p.name, "labels": p.labels, "overrides": list(p.overrides), "group": g,
         "run_dir": folder.relative(p.name)} for g, idx in enumerate(groups(cfgs)) for p in (points[i] for i in idx)]}
    folder.index_file.write_text(json.dumps(index, indent=2) + "\n")


def resume(sweep_dir, max_iterations: int | None = None, after_group: Callable[[Path], object] | None = None,
           accept_changes: bool = False, resume_with: str | None = None) -> int:
    folder = SweepFolder(sweep_dir)
    with lock.held([(folder.lock_file, folder.path)]):
        with lock.held(_point_locks(folder, [p["name"] for p in folder.index()["points"]])):
            return _run(folder, fresh=False, max_iterations=max_iterations, after_group=after_group,
                        accept_changes=accept_changes, resume_with=resume_with)


def _batches(runs: list) -> list[list]:
    """The points of a group to run as one program: all of them, unless they have no checkpoint
    step in common (a point resumed on its own between sweep jobs, or a full disk during the
    group's first save), then one at a time, each from its own newest step, so nothing is lost."""
    saved = [set(r.checkpoint_steps()) for r in runs]
    if len(runs) < 2 or not any(saved) or set.intersection(*saved):
        return [runs]
    where = "; ".join(f"{r.path.name}: {', '.join(map(str, sorted(s))) or 'none'}" for r, s in zip(runs, saved))
    if processes.is_primary():
        print(f"mjx-infant: the group's points have no checkpoint step in common ({where}); "
              "resuming them one at a time")
    return [[r] for r in runs]


def _run(folder: SweepFolder, fresh: bool, max_iterations: int | None, after_group,
         accept_changes: bool = False, resume_with: str | None = None) -> int:
    index = folder.index()["points"]
    resume_with = resume_with or f"mjx-infant resume {folder.path}"
    n_groups = 1 + max(p["group"] for p in index)

    def summarise(g):
        if after_group is not None and processes.is_primary():
            after_group(folder.path)
        processes.barrier(f"group {g} summarised")

    def settled(r):  # a failed point stays failed: the sweep goes on with the other groups
        return r.finished() or r.failed()

    for g in range(n_groups):
        runs = [r for r in (folder.run_folder(p) for p in index if p["group"] == g) if not settled(r)]
        if not runs:  # a group that a sweep job before this one finished
            continue
        for batch in ([runs] if fresh else _batches(runs)):
            code = develop.run_group([r.path for r in batch], fresh=fresh, max_iterations=max_iterations,
                                     desc=f"group {g + 1}/{n_groups} ({len(batch)} points)",
                                     accept_changes=accept_changes, resume_with=resume_with)
            summarise(g)
            if code > 1 or not all(settled(r) for r in batch):
                print(f"sweep stopped in group {g + 1} of {n_groups}; continue with `{resume_with}`")
                return code
    summarise(n_groups)
    failed = [p["name"] for p in index if folder.run_folder(p).failed()]
    if processes.is_primary():
        print(f"sweep done: {len(index)} points in {n_groups} group(s)"
              + (f", {len(failed)} failed ({', '.join(failed)}: see their summary.json)" if failed else "")
              + f"; summary in {folder.summary_file}")
    return 1 if failed else 0

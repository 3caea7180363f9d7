"""The phase landscape as a sweep: every phase pattern of a grid, or of the symmetrical-gait line,
gets its own gains-only searches of equal budget, at each of several progress:power ratios, all in
one vmapped program.

A pattern is the footfall of each limb as a fraction of the cycle after the left arm's. The grid
runs over x = RA - LA and y = RL - LA in steps of 1/grid, with the left leg the mirror image of
the right arm, LL = x + y (the left leg lags the right arm as the right leg lags the left arm).
Every primary gait is such a pattern (`GAITS`). Swapping left and right maps (x, y) to (-x, y), and
the body is left-right symmetric, so only x in [0, 1/2] is searched; the report fills the rest by
the mirror. The line (`--line N`) is the symmetrical gaits x = 1/2 in 1/N-cycle steps of
Hildebrand's D (`patterns.lags`' `d<D>`: y = 1/2 - D/100), its own mirror image, plus the pronk and
the bound. `--searches K` gives each cell K independent searches (an axis over `anneal.seed`); `--cells NAME ...`
keeps only the named cells of the line (e.g. the top few at a larger budget).
`--start-set NAME=VALUE` changes one of the start's scalar parameters in every cell (`START_SET`:
the torso's gains, the twist A_t and the torso oscillator's phase gamma_b), e.g. to map the
landscape without the twist.

Phases and footfalls: phi_i = phi_pace + gamma_i and a limb touches down at phi_i = 0, so a
footfall at phase f of the pacemaker's cycle needs gamma_i = -2 pi f (a larger gamma lands
earlier). A cell's footfalls count from the start's own left arm (gamma_LA stays the start's, the
others follow it), so that the torso oscillator's gamma_b keeps its phase relative to the limbs.

The landscape folder:

    landscape.json   the plan: grid or line, searches, ratios, iterations, start, cells (name, x, y,
                     gait; i, j on the grid, d on the line)
    sweep.yaml       the sweep file it runs (one point per cell x search x ratio)
    starts/          each cell's start parameters: the start's gains, the cell's phases
    sweep/           the sweep folder (`mjx-infant resume` works on it; the landscape's own command
                     resumes it and then writes the report)
    landscape.md, landscape_scores.json, landscape.png, landscape_hildebrand.png
                     `analysis.landscape.report`'s output
"""
from __future__ import annotations

import json
import shlex
from fractions import Fraction
from pathlib import Path

import jax.numpy as jnp
import yaml

from mjx_infant import experiment
from mjx_infant.control import patterns
from mjx_infant.control.params import DEV_GROUPS
from mjx_infant.control.patterns import footfalls, gamma
from mjx_infant.errors import UsageError
from mjx_infant.jobs import sweep
from mjx_infant.optim import objective

# the primary gaits' (x, y) = (RA - LA, RL - LA) footfall lags (control/patterns.py), by their names in the report
GAITS = {label: patterns.GAITS[key] for label, key in (
    ("in phase (pronk)", "pronk"), ("bound", "bound"), ("pace", "pace"), ("trot", "trot"),
    ("lateral-sequence walk", "ls_walk"), ("diagonal-sequence walk", "ds_walk"))}
START_SET = ("kpb", "kdb", "gamma_b", "twist")  # the start's scalars `--start-set` may change
STAGE = "efficient"  # the stage whose weights the search and the score use (alpha / w of the paper's last crawl)


def cell_name(i: int, j: int) -> str:
    return f"ra{i}-rl{j}"


def _named(x: float, y: float) -> str | None:
    """The report's name of the primary gait at (x, y), if it is one."""
    exact = lambda v: Fraction(v).limit_denominator(64)  # noqa: E731
    return next((n for n, (gx, gy) in GAITS.items() if (exact(gx), exact(gy)) == (exact(x), exact(y))), None)


def cells(grid: int) -> list[dict]:
    """The searched cells: x = i / grid for i in 0..grid/2, y = j / grid for j in 0..grid-1."""
    if grid < 2 or grid % 2:
        raise UsageError(f"--grid {grid}: an even number of steps per cycle, at least 2")
    return [{"name": cell_name(i, j), "i": i, "j": j, "x": i / grid, "y": j / grid, "gait": _named(i / grid, j / grid)}
            for i in range(grid // 2 + 1) for j in range(grid)]


def line_cells(line: int, only: list[str] = ()) -> list[dict]:
    """The symmetrical-gait line: cells d<D> for D = 100 k / line, k = 0..line-1, then the pronk and
    the bound (the asymmetrical gaits in phase and in anti-phase fore to hind); only the cells
    named in `only` where it names any."""
    if line < 2 or line % 2:
        raise UsageError(f"--line {line}: an even number of steps per cycle (so that the trot, D 50, is a cell), "
                         "at least 2")
    out = []
    for name in [f"d{100 * k / line:g}" for k in range(line)] + ["pronk", "bound"]:
        x, y = patterns.lags(name)
        out.append({"name": name, "x": x, "y": y, "d": float(name[1:]) if name.startswith("d") else None,
                    "gait": _named(x, y)})
    unknown = [n for n in only if n not in {c["name"] for c in out}]
    if unknown:
        raise UsageError(f"--cells {' '.join(unknown)}: not cells of --line {line}, whose cells are "
                         f"{' '.join(c['name'] for c in out)}")
    return [c for c in out if c["name"] in only] if only else out


def layout(grid: int | None, line: int | None, only: list[str] = ()) -> dict:
    """{"grid": G, "line": None, "only": []} or {"grid": None, "line": N, "only": names}: the grid
    unless --line, 8 by default; `only` (--cells) a subset of the line's cells."""
    if grid is not None and line is not None:
        raise UsageError(f"--grid {grid} and --line {line}: give one, the 2-D grid or the symmetrical line")
    if only and line is None:
        raise UsageError(f"--cells {' '.join(only)} needs --line: it keeps some of the line's cells")
    if line is not None:
        return {"grid": None, "line": line, "only": list(only)}
    return {"grid": 8 if grid is None else grid, "line": None, "only": []}


def commanded_d(x: float, y: float) -> float:
    """Hildebrand's D [%] of the pattern (x, y): the left arm's footfall after the left leg's."""
    return 100.0 * ((-(x + y)) % 1.0)


def mirror(i: int, grid: int) -> int:
    """The searched column whose mirror image is column i (x -> -x)."""
    return i if i <= grid // 2 else grid - i


def ratio_label(r: float) -> str:
    return f"r{r:g}"


def at_cell(p, x: float, y: float):
    """`p` (a `Params`) with the limbs' phases of the cell (x, y): its footfalls after `p`'s own left
    arm, so that the torso oscillator keeps its phase relative to the limbs (as the islands seed
    them); the same as LA = 0 from the hand-set start."""
    return p._replace(gamma=jnp.mod(p.gamma[0] + jnp.asarray(gamma(x, y), p.gamma.dtype), 2 * jnp.pi))


def footing(cfg) -> objective.Weights:
    """The weights a landscape searches and scores under, on `cfg`'s stages: `STAGE`'s alpha / w
    without the eye term."""
    return objective.weights(getattr(cfg.schedule.stages, STAGE).alpha, 0.0, cfg.objective.w)


def start_params(space, start: str, start_set: dict[str, float]):
    """The cells' common start: `start`'s parameters (the middle of every bound with '') with
    `start_set`'s scalars put in, each checked against its bounds."""
    unknown = sorted(set(start_set) - set(START_SET))
    if unknown:
        raise UsageError(f"--start-set {', '.join(unknown)}: not one of the start's scalars {list(START_SET)}")
    data = {**space.to_json(space.initial(start)), **start_set}
    return space.from_json(data, f"--start-set {start_set}")


def plan(config_path: str, out: Path, shape: dict, ratios: list[float], iterations: int, start: str,
         overrides: list[str] = (), searches: int = 1, start_set: dict | None = None) -> Path:
    """Writes the plan, the starts and the sweep file; returns the sweep file. `shape` is `layout`'s;
    `overrides` (key=value) apply to every point after the landscape's own settings; `start_set`
    (`start_params`) changes the start's scalars."""
    if searches < 1:
        raise UsageError(f"--searches {searches}: at least 1")
    if searches > 1 and shape["grid"] is not None:  # the grid's report reads one search per cell
        raise UsageError(f"--searches {searches} needs --line: the grid's report reads one search per cell")
    if not ratios or any(not r > 0 for r in ratios):
        raise UsageError(f"--ratios {ratios}: progress:power ratios must be positive numbers")
    if iterations < 1:
        raise UsageError(f"--iterations {iterations}: at least 1")
    cfg = experiment.load(config_path, list(overrides))
    space = experiment.space(cfg)
    start_set = dict(start_set or {})
    base = start_params(space, start, start_set)
    out.mkdir(parents=True, exist_ok=True)
    (out / "starts").mkdir(exist_ok=True)
    cs = cells(shape["grid"]) if shape["grid"] is not None else line_cells(shape["line"], shape["only"])
    for c in cs:
        p = at_cell(base, c["x"], c["y"])
        (out / "starts" / f"{c['name']}.json").write_text(json.dumps(space.to_json(p), indent=2) + "\n")
    gains = [f"gains:{g}" for g in DEV_GROUPS]
    chunk = max(d for d in range(1, cfg.run.chunk + 1) if iterations % d == 0)  # the schedule's total is its multiple
    spec = {
        "base": str(Path(config_path).resolve()),
        # each cell's own phases, and one population searching its gains (no islands re-seeding the phases)
        "set": {"schedule.order": [STAGE], "schedule.ramp": 0, "anneal.jump": 0.0, "anneal.random_start": [],
                "anneal.islands": [], "anneal.untrained": "given",
                f"schedule.stages.{STAGE}.iterations": iterations, f"schedule.stages.{STAGE}.groups": gains,
                f"schedule.stages.{STAGE}.eye": 0.0, "run.chunk": chunk,
                "run.checkpoint_every": chunk * max(1, cfg.run.checkpoint_every // chunk)},
        "axes": {
            "cell": {c["name"]: {"anneal.initial": str((out / "starts" / f"{c['name']}.json").resolve())} for c in cs},
            # independent searches differ only in their seed (a number: one program with the rest)
            **({"search": {f"s{k}": {"anneal.seed": cfg.anneal.seed + k} for k in range(searches)}}
               if searches > 1 else {}),
            "ratio": {ratio_label(r): {"objective.progress_ref": cfg.objective.progress_ref / r} for r in ratios},
        },
    }
    for item in overrides:
        key, value = item.split("=", 1)  # experiment.load above has checked the form
        spec["set"][key.strip()] = yaml.safe_load(value)
    path = out / "sweep.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    (out / "landscape.json").write_text(json.dumps(
        {"config": str(config_path), **shape, "searches": searches, "ratios": ratios, "iterations": iterations, "start": start or "",
         "overrides": list(overrides), "start_set": start_set,
         "calibrated": {"progress_ref": cfg.objective.progress_ref, "power_ref": cfg.objective.power_ref},
         "cells": cs}, indent=2) + "\n")
    return path


def read_plan(out: Path) -> dict:
    f = Path(out) / "landscape.json"
    if not f.is_file():
        raise UsageError(f"{out} is not a landscape folder: landscape.json is missing")
    # landscapes planned before --line, --searches, --start-set, --cells
    return {"line": None, "searches": 1, "start_set": {}, "only": [], **json.loads(f.read_text())}


def command(plan: dict, out: str | Path) -> str:
    """The command that plans, resumes and reports the landscape of `plan` in `out`."""
    shape = ["--line", str(plan["line"])] if plan["line"] is not None else ["--grid", str(plan["grid"])]
    shape += ["--cells", *plan["only"]] if plan["only"] else []
    return shlex.join(["mjx-infant", "landscape", plan["config"], "--out", str(out), *shape,
                       *(["--searches", str(plan["searches"])] if plan["searches"] > 1 else []),
                       "--ratios", *(f"{r:g}" for r in plan["ratios"]), "--iterations", str(plan["iterations"]),
                       *(["--start", plan["start"]] if plan["start"] else []),
                       *(a for k, v in plan["start_set"].items() for a in ("--start-set", f"{k}={v:g}")),
                       *(a for o in plan["overrides"] for a in ("--set", o))])


def run(config_path: str, out: str | Path, shape: dict, ratios: list[float], iterations: int, start: str,
        overrides: list[str] = (), searches: int = 1, after_group=None, start_set: dict | None = None) -> int:
    """Plans and runs the landscape's sweep, or resumes it where `out` holds one."""
    out = Path(out)
    sweep_dir = out / "sweep"
    asked = {**shape, "searches": searches, "ratios": ratios, "iterations": iterations, "start": start or "",
             "overrides": list(overrides), "start_set": dict(start_set or {})}
    # the same command resumes the landscape and then writes its report (a resumed sweep alone does not)
    again = command({"config": str(config_path), **asked}, out)
    if (sweep_dir / "sweep.json").is_file():
        had = read_plan(out)
        differ = {k: (had[k], v) for k, v in asked.items() if had[k] != v}
        if differ:
            raise UsageError(f"{out} holds a landscape planned with other settings "
                             + ", ".join(f"{k} {a} (asked {b})" for k, (a, b) in differ.items())
                             + "; give the same settings to resume it, or another folder")
        print(f"resuming the landscape in {out}")
        return sweep.resume(sweep_dir, after_group=after_group, resume_with=again)
    path = plan(config_path, out, shape, ratios, iterations, start, overrides, searches, start_set)
    return sweep.start(path, str(sweep_dir), overwrite=False, after_group=after_group, resume_with=again)

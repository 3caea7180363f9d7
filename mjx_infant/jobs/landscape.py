"""The phase landscape as a sweep: every phase pattern of a grid gets its own gains-only search of
equal budget, at each of several progress:power ratios, all in one vmapped program.

A pattern is the footfall of each limb as a fraction of the cycle after the left arm's. The grid
runs over x = RA - LA and y = RL - LA in steps of 1/grid, with the left leg the mirror image of
the right arm, LL = x + y (the left leg lags the right arm as the right leg lags the left arm).
Every primary gait is such a pattern (`GAITS`). Swapping left and right maps (x, y) to (-x, y), and
the body is left-right symmetric, so only x in [0, 1/2] is searched; the report fills the rest by
the mirror.

Phases and footfalls: phi_i = phi_pace + gamma_i and a limb touches down at phi_i = 0, so a
footfall at phase f of the pacemaker's cycle needs gamma_i = -2 pi f (a larger gamma lands
earlier).

The landscape folder:

    landscape.json   the plan: grid, ratios, iterations, start, cells (name, x, y, gait)
    sweep.yaml       the sweep file it runs (one point per cell x ratio)
    starts/          each cell's start parameters: the start's gains, the cell's phases
    sweep/           the sweep folder (`mjx-infant resume` works on it; the landscape's own command
                     resumes it and then writes the report)
    landscape.md, landscape_scores.json, landscape.png   `analysis.landscape.report`'s output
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

# the primary gaits' (x, y) = (RA - LA, RL - LA) footfall lags (control/patterns.py), by their names in the report
GAITS = {label: patterns.GAITS[key] for label, key in (
    ("in phase (pronk)", "pronk"), ("bound", "bound"), ("pace", "pace"), ("trot", "trot"),
    ("lateral-sequence walk", "ls_walk"), ("diagonal-sequence walk", "ds_walk"))}
STAGE = "efficient"  # the stage whose weights the search and the score use (alpha / w of the paper's last crawl)


def cell_name(i: int, j: int) -> str:
    return f"ra{i}-rl{j}"


def cells(grid: int) -> list[dict]:
    """The searched cells: x = i / grid for i in 0..grid/2, y = j / grid for j in 0..grid-1."""
    if grid < 2 or grid % 2:
        raise UsageError(f"--grid {grid}: an even number of steps per cycle, at least 2")
    named = {(Fraction(x).limit_denominator(64), Fraction(y).limit_denominator(64)): n for n, (x, y) in GAITS.items()}
    return [{"name": cell_name(i, j), "i": i, "j": j, "x": i / grid, "y": j / grid,
             "gait": named.get((Fraction(i, grid), Fraction(j, grid)))}
            for i in range(grid // 2 + 1) for j in range(grid)]


def mirror(i: int, grid: int) -> int:
    """The searched column whose mirror image is column i (x -> -x)."""
    return i if i <= grid // 2 else grid - i


def ratio_label(r: float) -> str:
    return f"r{r:g}"


def plan(config_path: str, out: Path, grid: int, ratios: list[float], iterations: int, start: str,
         overrides: list[str] = ()) -> Path:
    """Writes the plan, the starts and the sweep file; returns the sweep file. `overrides`
    (key=value) apply to every point after the landscape's own settings."""
    if not ratios or any(not r > 0 for r in ratios):
        raise UsageError(f"--ratios {ratios}: progress:power ratios must be positive numbers")
    if iterations < 1:
        raise UsageError(f"--iterations {iterations}: at least 1")
    cfg = experiment.load(config_path, list(overrides))
    space = experiment.space(cfg)
    base = space.initial(start)
    out.mkdir(parents=True, exist_ok=True)
    (out / "starts").mkdir(exist_ok=True)
    cs = cells(grid)
    for c in cs:
        p = base._replace(gamma=jnp.asarray(gamma(c["x"], c["y"]), base.gamma.dtype))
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
            "ratio": {ratio_label(r): {"objective.progress_ref": cfg.objective.progress_ref / r} for r in ratios},
        },
    }
    for item in overrides:
        key, value = item.split("=", 1)  # experiment.load above has checked the form
        spec["set"][key.strip()] = yaml.safe_load(value)
    path = out / "sweep.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    (out / "landscape.json").write_text(json.dumps(
        {"config": str(config_path), "grid": grid, "ratios": ratios, "iterations": iterations, "start": start or "",
         "overrides": list(overrides),
         "calibrated": {"progress_ref": cfg.objective.progress_ref, "power_ref": cfg.objective.power_ref},
         "cells": cs}, indent=2) + "\n")
    return path


def read_plan(out: Path) -> dict:
    f = Path(out) / "landscape.json"
    if not f.is_file():
        raise UsageError(f"{out} is not a landscape folder: landscape.json is missing")
    return json.loads(f.read_text())


def run(config_path: str, out: str | Path, grid: int, ratios: list[float], iterations: int, start: str,
        overrides: list[str] = (), after_group=None) -> int:
    """Plans and runs the landscape's sweep, or resumes it where `out` holds one."""
    out = Path(out)
    sweep_dir = out / "sweep"
    # the same command resumes the landscape and then writes its report (a resumed sweep alone does not)
    again = shlex.join(["mjx-infant", "landscape", str(config_path), "--out", str(out), "--grid", str(grid),
                        "--ratios", *(f"{r:g}" for r in ratios), "--iterations", str(iterations),
                        *(["--start", start] if start else []), *(a for o in overrides for a in ("--set", o))])
    if (sweep_dir / "sweep.json").is_file():
        had = read_plan(out)
        asked = {"grid": grid, "ratios": ratios, "iterations": iterations, "start": start or "",
                 "overrides": list(overrides)}
        differ = {k: (had[k], v) for k, v in asked.items() if had[k] != v}
        if differ:
            raise UsageError(f"{out} holds a landscape planned with other settings "
                             + ", ".join(f"{k} {a} (asked {b})" for k, (a, b) in differ.items())
                             + "; give the same settings to resume it, or another folder")
        print(f"resuming the landscape in {out}")
        return sweep.resume(sweep_dir, after_group=after_group, resume_with=again)
    path = plan(config_path, out, grid, ratios, iterations, start, overrides)
    return sweep.start(path, str(sweep_dir), overwrite=False, after_group=after_group, resume_with=again)

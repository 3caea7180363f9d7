"""A study's common final evaluation: every point of a sweep of arms x seeds re-simulated and
measured on the same criteria, whatever objective its arm was trained under, and scored with one
common score.

- crawls: forward at least `CRAWL_DISTANCE` in the first `CRAWL_SECONDS` without falling;
- the gait (`gait.summarize`, after the analysis transient): name, Hildebrand's full name, D and the
  legs' duty factor (his diagram's axes), the largest
  stride-period CV over the limbs, the roll limit-cycle verdict, the speed after the transient;
- cost of transport: the actuators' work over the episode / (body weight x forward distance).

The common score of a parameter set is U under the reference arm's last-stage weights on fresh
rollouts: its mean and SD over `SCORE_KEYS` initial-state draws of the training episode's length.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mjx_infant import experiment
from mjx_infant.analysis import gait, motion
from mjx_infant.control.rollout import Terms
from mjx_infant.errors import UsageError
from mjx_infant.jobs import simulate
from mjx_infant.jobs.runfolder import RunFolder, SweepFolder, is_sweep
from mjx_infant.optim import objective

CRAWL_DISTANCE = 0.2  # [m]
CRAWL_SECONDS = 5.0  # [s]
ARM_KEY = "arm"  # the sweep's named axis of conditions
SEED_KEY = "anneal.seed"
SCORE_KEYS = 8  # rollouts per common score


def finite_or_none(v):
    return float(v) if np.isfinite(v) else None


def measure(terms: dict, traces: dict, cfg: experiment.AnalysisConfig, mass: float) -> dict:
    """The common criteria for one re-simulated parameter set (terms and traces as numpy); a
    non-finite state counts as a fall."""
    t, x = traces["time"], traces["base"][:, 0]
    k = min(int(np.searchsorted(t, CRAWL_SECONDS - 1e-9)), len(t) - 1)
    fell = bool(terms["fell"]) or bool(terms["nonfinite"])
    fall_time = min(float(terms["fall_time"]), float(terms["nonfinite_time"])) if fell else math.inf
    forward_5 = float(x[k] - x[0])
    s = gait.summarize(traces, cfg, fell=fell)
    cv = [v for v in s["stride_period_cv"].values() if np.isfinite(v)]
    return {
        "crawls": bool(forward_5 >= CRAWL_DISTANCE and fall_time > CRAWL_SECONDS),
        "forward_5s": forward_5, "forward": float(terms["forward"]), "fell": fell,
        "fall_time_s": fall_time if fell else None,
        "gait": s["gait"], "hildebrand": s["hildebrand"], "hind_duty_percent": finite_or_none(s["hind_duty_percent"]),
        "diagonality_percent": finite_or_none(s["diagonality_percent"]),
        "diagonal_in_phase": s["diagonal_in_phase"],
        "stride_period_cv_max": max(cv) if len(cv) == 4 else None, "limit_cycle": s["limit_cycle"],
        "speed_m_per_s": finite_or_none(s["speed_m_per_s"]),
        "cost_of_transport": finite_or_none(motion.cost_of_transport(terms["power"], mass, terms["forward"])),
    }


@dataclass
class Point:
    name: str
    arm: str
    seed: str
    run_dir: Path


def points(folder: SweepFolder) -> list[Point]:
    if not is_sweep(folder.path):
        raise UsageError(f"{folder.path} is not a sweep folder (no sweep.json): `mjx-infant study` reads the "
                         "folder that `mjx-infant sweep` wrote")
    out = []
    for p in folder.index()["points"]:
        labels = p["labels"]
        if ARM_KEY not in labels:
            raise UsageError(f"{folder.path} is not a study: its sweep has no axis named {ARM_KEY!r} "
                             f"(its axes: {sorted(labels)})")
        out.append(Point(p["name"], labels[ARM_KEY], labels.get(SEED_KEY, "0"), folder.run_folder(p).path))
    return out


def reference_config(folder: SweepFolder, reference: str) -> experiment.Config:
    """The config of the `reference` arm's first point."""
    pts = points(folder)
    arms = list(dict.fromkeys(p.arm for p in pts))
    if reference not in arms:
        raise UsageError(f"the reference arm {reference!r} is not among the study's arms {arms}")
    return RunFolder(next(p.run_dir for p in pts if p.arm == reference)).load_config()


def _given_files(compare) -> list[Path]:
    missing = [str(c) for c in compare if not Path(c).is_file()]
    if missing:
        raise UsageError(f"--compare {missing[0]}: no such parameter file")
    return [Path(c) for c in compare]


def _jobs(folder: SweepFolder, compare, reference: str) -> list[tuple]:
    """(row labels, config, source) of every point (source: its RunFolder) and of each params JSON
    in `compare` (source: its Path; config: the `reference` arm's)."""
    jobs = []
    for pt in points(folder):
        run = RunFolder(pt.run_dir)
        if not run.best_params_file.is_file():
            raise UsageError(f"{run.path} has no {run.best_params_file.name}: run or resume the sweep first")
        jobs.append(({"point": pt.name, "arm": pt.arm, "seed": pt.seed}, run.load_config(), run))
    if compare:
        ref_cfg = reference_config(folder, reference)
        jobs += [({"point": None, "arm": c.name, "seed": None}, ref_cfg, c) for c in _given_files(compare)]
    return jobs


def evaluate(sweep_dir: str | Path, seconds: float = 10.0, chains: bool = True, seed: int = 0,
             compare=(), reference: str = "paper") -> list[dict]:
    """One row per re-simulated parameter set: the point, `which` ('best', 'chain' or 'given'),
    the chain index, and `measure`'s criteria. Every point is re-simulated with its own config,
    `seconds` long, from the rollout key `seed`; each params JSON in `compare` (row arm: its file
    name) with the `reference` arm's config."""
    import jax

    rows, cache = [], {}
    for labels, cfg, source in _jobs(SweepFolder(sweep_dir), compare, reference):
        sim = simulate.simulator(cfg, seconds, traces=True, cache=cache)
        if isinstance(source, Path):
            params, which = [sim.space.load(source)], [("given", None)]
        else:
            params, which = [sim.space.load(source.best_params_file)], [("best", None)]
            if chains and source.chains_best_file.is_file():
                xs, _ = source.chains_best()
                params += [sim.space.from_unit(jax.numpy.asarray(x)) for x in xs]
                which += [("chain", i) for i in range(len(xs))]
        terms, traces = sim.many(simulate.stack(params), jax.numpy.stack([jax.random.key(seed)] * len(params)))
        mass = sim.infant.mass
        for j, (kind, chain) in enumerate(which):
            one = measure({k: v[j] for k, v in terms.items()}, {k: v[j] for k, v in traces.items()},
                          sim.cfg.analysis, mass)
            rows.append({**labels, "which": kind, "chain": chain, **one})
    return rows


def final_weights(cfg: experiment.Config) -> objective.Weights:
    """The weights of `cfg`'s last stage, the common score's."""
    last = getattr(cfg.schedule.stages, cfg.schedule.order[-1])
    wt = objective.weights(last.alpha, last.eye, cfg.objective.w)
    return objective.Weights(*(float(v) for v in wt))


def score(cfg: experiment.Config, params, final: objective.Weights, scales: objective.Scales,
          keys: int = SCORE_KEYS, seed: int = 1, cache: dict | None = None) -> dict:
    """The common score of one parameter set (a `Params`) under `cfg`: U under the weights `final`
    and `scales`, over `keys` rollouts (keys split from `seed`) of `cfg`'s training length; its
    mean, SD and the fraction of rollouts that fell. `cache` keeps compiled rollouts between calls."""
    import jax

    sim = simulate.simulator(cfg, cache=cache)
    terms, _ = sim.many(simulate.stack([params] * keys), jax.random.split(jax.random.key(seed), keys))
    u = np.asarray(jax.vmap(lambda t: objective.cost(t, final, scales))(Terms(**terms)), np.float64)
    return {"score": float(np.mean(u)), "score_sd": float(np.std(u)),
            "fell_rate": float(np.mean(terms["fell"] | terms["nonfinite"]))}


def scores(sweep_dir: str | Path, compare=(), reference: str = "paper", keys: int = SCORE_KEYS,
           seed: int = 1) -> list[dict]:
    """`score` of every point's final best and of each params JSON in `compare`, under the
    `reference` arm's last-stage weights and scales; points with their own config, the given sets
    with the reference arm's."""
    folder = SweepFolder(sweep_dir)
    ref_cfg = reference_config(folder, reference)
    final, scales = final_weights(ref_cfg), objective.scales(ref_cfg.objective, ref_cfg.episode.seconds)
    rows, cache = [], {}
    for labels, cfg, source in _jobs(folder, compare, reference):
        given = isinstance(source, Path)
        params = experiment.space(cfg).load(source if given else source.best_params_file)
        labels = {**labels, "which": "given" if given else "best"}
        rows.append({**labels, **score(cfg, params, final, scales, keys, seed, cache)})
    return rows
